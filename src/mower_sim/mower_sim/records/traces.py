"""Observed traces of a run (no rclpy): what the launcher's monitor and ``mower-report`` both
collect, and the arrays the metrics are computed from.

Samples are stored in preallocated numeric arrays grown in chunks (``ChannelStore``), never as
one Python object per sample: a stamp (int64) and the channel values (float64) per row, so a
motor sample of 9 channels costs 80 bytes, 8.9 bytes per channel, however long the mission.
"""

from __future__ import annotations

import os
from collections import deque
from typing import Any, Sequence

import numpy as np

# The named channels of the state messages (mower_msgs_py.topics; repeated here so this
# module needs no ROS import, and checked equal by tests/ros/test_bags.py).
MOTOR_CHANNELS = ('setpoint', 'filtered_setpoint', 'speed', 'speed_error', 'surface',
                  'disturbance_estimate', 'voltage', 'command_voltage', 'sequence')
TRACKING_CHANNELS = ('x_error', 'y_error', 'heading_error', 'desired_heading',
                     'desired_heading_rate', 'linear_speed', 'angular_speed', 'limit_scale',
                     'x', 'y')
# The true pose (ground_truth/odom of a simulation or the emulator): x, y [m], yaw [rad].
TRUTH_CHANNELS = ('true_x', 'true_y', 'true_theta')
WHEELS = ('left', 'right')
CHUNK_ROWS = 8192            # rows allocated at a time (0.6 MB for 8 channels)


class SampleCounter:
    """The encoder samples a driver (or the plant) published, counted from its own
    ``joint_states`` in constant memory: how many are stamped within the window the
    controllers answered, ``[first, last]``, which is known only as the run goes.

    Stamps received before ``first`` is known wait in a bounded queue (a driver may run long
    before the monitor, those are all before ``first``); stamps of the last ``TAIL`` samples
    are kept to take off those after ``last`` at the end.
    """

    EARLY = 100_000          # stamps held until the window opens (100 s at 1 kHz)
    TAIL = 20_000            # the newest stamps held (20 s at 1 kHz)

    def __init__(self) -> None:
        self.first: int | None = None
        self.count = 0                     # stamps at or after ``first`` (once known)
        self._early: deque[int] = deque(maxlen=self.EARLY)
        self._tail: deque[int] = deque(maxlen=self.TAIL)

    def add(self, stamp: int) -> None:
        self._tail.append(stamp)
        if self.first is None:
            self._early.append(stamp)
        elif stamp >= self.first:
            self.count += 1

    def open(self, first: int) -> None:
        """The first answered stamp: the window starts there."""
        if self.first is None:
            self.first = first
            self.count = sum(1 for s in self._early if s >= first)
            self._early.clear()

    def within(self, last: int) -> int:
        """Samples stamped in ``[first, last]`` (0 before the window opened)."""
        if self.first is None:
            return 0
        return self.count - sum(1 for s in self._tail if s > last)


class ChannelStore:
    """Stamped rows of ``width`` float64 channels, in stamp order, in fixed-size chunks.

    Chunks are allocated as rows arrive and never copied, so the memory held is the rows kept
    plus at most one partly filled chunk. A row whose stamp is not newer than the last one
    kept (a re-sent answer, repeated unchanged) is not stored again; it is counted in
    ``repeated``.
    """

    def __init__(self, width: int, chunk: int = CHUNK_ROWS) -> None:
        self.width = width
        self._chunk = chunk
        self._stamps: list[np.ndarray] = []
        self._values: list[np.ndarray] = []
        self._fill = chunk            # rows used in the newest chunk
        self.count = 0
        self.repeated = 0
        self.released = 0             # rows handed on by ``split`` (scored, written)
        self.last_stamp: int | None = None
        self.first_values: np.ndarray | None = None    # the oldest row ever kept

    def __len__(self) -> int:
        return self.count

    def append(self, stamp: int, values: Sequence[float]) -> bool:
        """Keep one row; False if it was not newer than the last one (not stored)."""
        if self.last_stamp is not None and stamp <= self.last_stamp:
            self.repeated += 1
            return False
        if self.first_values is None:
            self.first_values = np.array(values, dtype=np.float64)
        if self._fill == self._chunk:
            self._stamps.append(np.empty(self._chunk, dtype=np.int64))
            self._values.append(np.empty((self._chunk, self.width), dtype=np.float64))
            self._fill = 0
        self._stamps[-1][self._fill] = stamp
        self._values[-1][self._fill] = values
        self._fill += 1
        self.count += 1
        self.last_stamp = stamp
        return True

    def stamps(self) -> np.ndarray:
        if not self._stamps:
            return np.empty(0, dtype=np.int64)
        return np.concatenate(self._stamps[:-1] + [self._stamps[-1][:self._fill]])

    def last_values(self) -> np.ndarray:
        """The newest row (one must have been kept, held or handed on)."""
        if not self.count:
            return self._last_row
        return self._values[-1][self._fill - 1]

    def columns(self, rows: np.ndarray | None = None,
                release: bool = False) -> list[np.ndarray]:
        """Every channel as its own array, of every row (or of ``rows``, indices), filled
        chunk by chunk: no copy of the whole store is made on the way, and with ``release``
        each chunk is freed once copied, so the memory held never exceeds the store's by
        more than a chunk (the store is empty afterwards)."""
        out = [np.empty(self.count, dtype=np.float64) for _ in range(self.width)]
        at = 0
        last = len(self._values) - 1
        for k in range(len(self._values)):
            n = self._fill if k == last else self._chunk
            chunk = self._values[k]
            for i in range(self.width):
                out[i][at:at + n] = chunk[:n, i]
            at += n
            if release:
                self._values[k] = self._stamps[k] = np.empty(0)
        if release:
            self._values, self._stamps, self._fill, self.count = [], [], self._chunk, 0
            self.last_stamp = None
        return out if rows is None else [c[rows] for c in out]

    @property
    def total(self) -> int:
        """Rows kept since the start, handed on or held."""
        return self.count + self.released

    def split(self, stamp: int) -> 'ChannelStore':
        """Hand the rows stamped up to ``stamp`` over to a new store, returned; this one
        keeps the newer rest. Full chunks move without a copy; the rest (the few rows past
        ``stamp``: how far one stream runs ahead of another) is copied into one chunk."""
        head = ChannelStore(self.width, self._chunk)
        if not self.count:
            return head
        stamps = self.stamps()
        k = int(np.searchsorted(stamps, stamp, side='right'))
        if k == 0:
            return head
        full = k // self._chunk
        head._stamps, head._values = self._stamps[:full], self._values[:full]
        rest_stamps = stamps[full * self._chunk:]
        rest_values = np.concatenate(
            self._values[full:-1] + [self._values[-1][:self._fill]]) if \
            len(self._values) > full else np.empty((0, self.width))
        part = k - full * self._chunk
        if part:
            head._stamps.append(rest_stamps[:part].copy())
            head._values.append(rest_values[:part].copy())
            head._fill = part
        head.count, head.last_stamp = k, int(stamps[k - 1])
        head.first_values = self.first_values
        left = self.count - k
        if not left:
            self._last_row = rest_values[part - 1].copy() if part else \
                head._values[-1][head._chunk - 1].copy()
        self._stamps, self._values, self._fill = [], [], self._chunk
        for at in range(0, left, self._chunk):      # the rest, in chunks as appended
            n = min(self._chunk, left - at)
            self._stamps.append(np.empty(self._chunk, dtype=np.int64))
            self._values.append(np.empty((self._chunk, self.width), dtype=np.float64))
            self._stamps[-1][:n] = rest_stamps[part + at:part + at + n]
            self._values[-1][:n] = rest_values[part + at:part + at + n]
            self._fill = n
        self.count = left
        self.released += k
        return head

    @property
    def nbytes(self) -> int:
        """Memory held (allocated rows, used or not)."""
        return sum(a.nbytes for a in self._stamps) + sum(a.nbytes for a in self._values)


class TraceSet:
    """Motor-controller states per wheel and tracking errors, each in stamp order [ns]."""

    def __init__(self) -> None:
        self.motor = {w: ChannelStore(len(MOTOR_CHANNELS)) for w in WHEELS}
        self.tracking = ChannelStore(len(TRACKING_CHANNELS))
        self.truth = ChannelStore(len(TRUTH_CHANNELS))      # ground_truth/odom, if any

    def states_lost(self, from_first: bool = False) -> int:
        """States a controller offered, up to the last one held, that are not held (its
        ``sequence`` channel counts from 1; the larger count of the two wheels).

        ``from_first``: count from the first state held, not from the controller's first
        (on a robot the driver, and so the controllers, run before the monitor is matched).
        """
        column = MOTOR_CHANNELS.index('sequence')
        lost = 0
        for store in self.motor.values():
            if store.total and store.first_values is not None:
                first = int(store.first_values[column]) if from_first else 1
                lost = max(lost, int(store.last_values()[column]) - first + 1 - store.total)
        return lost

    def add_motor(self, wheel: str, stamp: int, values: Sequence[float]) -> None:
        self.motor[wheel].append(stamp, values)

    def add_tracking(self, stamp: int, values: Sequence[float]) -> None:
        self.tracking.append(stamp, values)

    def add_truth(self, stamp: int, x: float, y: float, yaw: float) -> None:
        self.truth.append(stamp, (x, y, yaw))

    def complete_until(self) -> int | None:
        """The newest stamp up to which both wheels' states and the tracking error are in."""
        last = [s.last_stamp for s in (*self.motor.values(), self.tracking)]
        known = [s for s in last if s is not None]
        return min(known) if len(known) == len(last) else None

    def take_until(self, stamp: int, origin: int = 0) -> dict[str, np.ndarray]:
        """The aligned arrays (as ``arrays``) of the rows stamped up to ``stamp``, removed
        from the stores: a streamed run hands them on chunk by chunk and holds only the rows
        past the newest complete stamp. ``origin`` [ns] is subtracted from the times."""
        head = TraceSet()
        head.motor = {w: store.split(stamp) for w, store in self.motor.items()}
        head.tracking = self.tracking.split(stamp)
        head.truth = self.truth.split(stamp)
        return head.arrays(release=True, origin=origin)

    def rows_held(self) -> int:
        """Rows of every store held now."""
        return sum(len(s) for s in (*self.motor.values(), self.tracking, self.truth))

    def latest_time(self) -> float:
        """Newest time [s] both wheels have a state for."""
        last = [s.last_stamp for s in self.motor.values()]
        known = [s for s in last if s is not None]
        return min(known) * 1e-9 if len(known) == len(last) else 0.0

    @property
    def nbytes(self) -> int:
        return sum(s.nbytes for s in (*self.motor.values(), self.tracking, self.truth))

    def arrays(self, relative: bool = False, release: bool = False,
               origin: int | None = None) -> dict[str, np.ndarray]:
        """Aligned arrays: the motor samples both wheels answered, and the tracking samples.

        ``relative`` measures time from the first sample (a robot's wall-clock stamps);
        ``release`` empties the stores on the way (the end of a run: half the memory).
        """
        left, right = self.motor['left'], self.motor['right']
        stamps, i_left, i_right = np.intersect1d(left.stamps(), right.stamps(),
                                                 assume_unique=True, return_indices=True)
        kstamps = self.tracking.stamps()
        firsts = [int(a[0]) for a in (stamps, kstamps) if len(a)]
        if origin is None:
            origin = min(firsts) if relative and firsts else 0
        out: dict[str, np.ndarray] = {'t': (stamps - origin) * 1e-9}
        for wheel, index in (('left', i_left), ('right', i_right)):
            store = self.motor[wheel]
            rows = None if len(index) == len(store) else index    # all rows, in order
            for name, column in zip(MOTOR_CHANNELS, store.columns(rows, release)):
                out[f'{name}_{wheel}'] = column
        out['t_kin'] = (kstamps - origin) * 1e-9
        for name, column in zip(TRACKING_CHANNELS, self.tracking.columns(release=release)):
            out[name] = column
        if len(self.truth) and len(kstamps):
            out.update(truth_at(kstamps, self.truth.stamps(),
                                self.truth.columns(release=release)))
        return out


def truth_at(stamps: np.ndarray, truth_stamps: np.ndarray,
             truth: list[np.ndarray]) -> dict[str, np.ndarray]:
    """The true pose at the tracking samples' ``stamps`` [ns]: the sample of the same stamp
    where there is one (a simulation stamps both alike: the same bits as offline), else
    interpolated between the two around it (a robot's truth comes at its own times).
    ``truth_rows``: the tracking samples within the truth's span, which the columns cover."""
    inside = np.flatnonzero((stamps >= truth_stamps[0]) & (stamps <= truth_stamps[-1]))
    at = stamps[inside]
    idx = np.clip(np.searchsorted(truth_stamps, at), 0, len(truth_stamps) - 1)
    exact = truth_stamps[idx] == at
    out: dict[str, np.ndarray] = {'truth_rows': inside}
    for name, column in zip(TRUTH_CHANNELS, truth):
        if name == 'true_theta':
            column = np.unwrap(column)
        values = np.interp(at.astype(float), truth_stamps.astype(float), column)
        values[exact] = column[idx[exact]]
        if name == 'true_theta':
            values = np.angle(np.exp(1j * values))
            values[exact] = truth[2][idx[exact]]
        out[name] = values
    return out


class TraceFile:
    """``--traces OUT.npz`` written as a streamed run goes: each chunk's columns are appended
    to raw files beside ``path``, and ``close`` writes the ``.npz`` (the arrays ``np.load``
    gives, as ``arrays`` would have) by copying them block by block: the memory of a block,
    not of the run. ``truth_rows`` are offset to index the whole run's tracking samples."""

    BLOCK = 1 << 20

    def __init__(self, path: str) -> None:
        import tempfile
        self.path = path
        self._dir = tempfile.mkdtemp(prefix='.traces-', dir=os.path.dirname(
            os.path.abspath(path)))
        self._files: dict[str, tuple[Any, np.dtype]] = {}
        self._tracking = 0

    def add(self, chunk: dict[str, np.ndarray]) -> None:
        for name, column in chunk.items():
            if name == 'truth_rows':
                column = column + self._tracking
            column = np.ascontiguousarray(column)
            if name not in self._files:
                self._files[name] = (open(os.path.join(self._dir, name), 'wb'), column.dtype)
            handle, dtype = self._files[name]
            handle.write(column.astype(dtype, copy=False).tobytes())
        self._tracking += len(chunk.get('t_kin', ()))

    def discard(self) -> None:
        """A run that failed: the raw files go, no ``.npz`` is written."""
        import shutil
        for handle, _ in self._files.values():
            handle.close()
        shutil.rmtree(self._dir, ignore_errors=True)

    def close(self) -> None:
        import shutil
        import zipfile
        try:
            with zipfile.ZipFile(self.path, 'w', allowZip64=True) as archive:
                for name, (handle, dtype) in self._files.items():
                    handle.close()
                    raw = os.path.join(self._dir, name)
                    count = os.path.getsize(raw) // dtype.itemsize
                    with archive.open(f'{name}.npy', 'w', force_zip64=True) as out, \
                            open(raw, 'rb') as src:
                        np.lib.format.write_array_header_1_0(out, {
                            'descr': np.lib.format.dtype_to_descr(dtype),
                            'fortran_order': False, 'shape': (count,)})
                        shutil.copyfileobj(src, out, self.BLOCK)
        finally:
            shutil.rmtree(self._dir, ignore_errors=True)
