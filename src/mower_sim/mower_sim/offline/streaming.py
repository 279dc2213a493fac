"""Scoring a tracking run chunk by chunk, so a mission of hours needs the memory of one chunk.

``StreamScore`` is the ``sink`` of ``simulator.simulate_tracking``: it keeps running figures
(no traces) and gives the metrics of ``metrics.tracking_summary`` that can be had that way,
by the same definitions (equal to the whole-run ones up to rounding, tested in
tests/sim/test_streaming.py):

- settle times and ``in_band_until_end``: the sample after the last one out of band;
- ``max_abs_error_after_settle``: a running maximum, restarted at each excursion;
- peaks of voltage, command and wheel speed, the saturation fraction;
- ``transient_ripple_V``: the residual around the centred 10 ms average from 0.2 s on, with
  the 10 ms that straddle two chunks carried over;
- for a lawn, the coverage (``mower_sim.offline.coverage.CoverageMeter``, which the whole run's
  figures come from too: the same blocks, the same bits): the mowed area grown block by block
  (a union of swept strips, whose outline is bounded by the lawn's, not by the mission's
  length), the missed patches, the body clearance and the time in the free space.

Not streamed: the steady-state ``voltage_jitter_V`` and ``voltage_ripple_V``, which are
measured in windows known only at the end of the run (after the last error settled).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from mower_sim.offline.metrics import JITTER_AVERAGE_S, TRANSIENT_FROM_S
from mower_sim.offline.columns import KIN_COLUMNS, MOTOR_COLUMNS

# The observed traces' names (mower_sim.records.traces: the monitor's arrays) of the simulator's
# columns that StreamScore reads; the rest are zero in an observed chunk.
OBSERVED_MOTOR = {'t': 't', 'voltage_left': 'voltage_left', 'voltage_right': 'voltage_right',
                  'command_left': 'command_voltage_left',
                  'command_right': 'command_voltage_right',
                  'speed_left': 'speed_left', 'speed_right': 'speed_right',
                  'setpoint_left': 'setpoint_left', 'setpoint_right': 'setpoint_right',
                  'filtered_left': 'filtered_setpoint_left',
                  'filtered_right': 'filtered_setpoint_right',
                  'estimate_left': 'disturbance_estimate_left',
                  'estimate_right': 'disturbance_estimate_right'}
OBSERVED_KIN = {'t': 't_kin', 'x': 'x', 'y': 'y', 'x_error': 'x_error', 'y_error': 'y_error',
                'heading_error': 'heading_error', 'desired_heading': 'desired_heading',
                'linear_speed': 'linear_speed', 'angular_speed': 'angular_speed',
                'limit_scale': 'limit_scale', 'true_x': 'true_x', 'true_y': 'true_y',
                'true_theta': 'true_theta'}


def observed_chunk(arrays: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """The ``(motor, kin)`` record of the simulator (``MOTOR_COLUMNS``, ``KIN_COLUMNS``) of
    a chunk of observed traces (``TraceSet.take_until``), for ``StreamScore``."""
    def record(columns: tuple[str, ...], names: dict[str, str], rows: int) -> np.ndarray:
        out = np.zeros((rows, len(columns)))
        for i, column in enumerate(columns):
            name = names.get(column)
            if name in arrays and len(arrays[name]) == rows:
                out[:, i] = arrays[name]
        return out
    return (record(MOTOR_COLUMNS, OBSERVED_MOTOR, len(arrays['t'])),
            record(KIN_COLUMNS, OBSERVED_KIN, len(arrays['t_kin'])))


SIDES = ('left', 'right')


class _Settle:
    """Settle time of one error: the time of the sample after its last excursion."""

    def __init__(self, band: float) -> None:
        self.band = band
        self.t0: float | None = None
        self.since: float | None = None       # first sample after the last excursion
        self.open = False                     # the last sample seen was out of band
        self.peak = 0.0                        # largest |e| since then

    def update(self, t: np.ndarray, e: np.ndarray) -> None:
        if len(t) == 0:
            return
        if self.t0 is None:
            self.t0 = float(t[0])
            self.since = float(t[0])
        a = np.abs(e)
        out = np.flatnonzero(a > self.band)
        if self.open:                         # the excursion ended at the chunk's start
            self.since, self.open, self.peak = float(t[0]), False, 0.0
        if len(out):
            last = int(out[-1])
            if last == len(t) - 1:
                self.open, self.peak = True, 0.0
                return
            self.since, self.peak = float(t[last + 1]), 0.0
            a = a[last + 1:]
        self.peak = max(self.peak, float(a.max()) if len(a) else 0.0)

    def result(self) -> tuple[float | None, float | None]:
        """``(settle time, largest |e| after it)``: measured from the run's start, t = 0, as
        ``metrics.settle_time`` measures it."""
        if self.open or self.since is None or self.t0 is None:
            return None, None
        return self.since, self.peak


class _Ripple:
    """Half the peak-to-peak of ``u`` minus its centred moving average, streamed."""

    def __init__(self, dt: float, start: float) -> None:
        # Streamed runs are offline, on a regular grid: this many samples are the 10 ms of
        # metrics.moving_average.
        self.width = max(1, int(round(JITTER_AVERAGE_S / dt))) | 1
        self.start = start
        self.t0: float | None = None
        self.tail_t = np.zeros(0)
        self.tail_u = np.zeros(0)
        self.pending_t = np.zeros(0)          # residuals not yet known to be inside the run
        self.pending_r = np.zeros(0)
        self.low, self.high = np.inf, -np.inf

    def update(self, t: np.ndarray, u: np.ndarray) -> None:
        if len(t) == 0:
            return
        if self.t0 is None:
            self.t0 = float(t[0])
        half = self.width // 2
        tt = np.concatenate([self.tail_t, t])
        uu = np.concatenate([self.tail_u, u])
        # Centred averages where the whole window is at hand (the run's first samples get
        # the one-sided average of the whole-run metric; they are left out below anyway).
        c = np.concatenate(([0.0], np.cumsum(uu)))
        first = 0 if len(self.tail_t) == 0 else half
        idx = np.arange(first, len(uu) - half)
        lo = np.clip(idx - half, 0, len(uu))
        hi = idx + half + 1
        r = uu[idx] - (c[hi] - c[lo]) / (hi - lo)
        self.pending_t = np.concatenate([self.pending_t, tt[idx]])
        self.pending_r = np.concatenate([self.pending_r, r])
        keep = 2 * half
        self.tail_t, self.tail_u = tt[-keep:], uu[-keep:]
        self._commit(float(t[-1]) - JITTER_AVERAGE_S)

    def _commit(self, until: float) -> None:
        assert self.t0 is not None
        t, r = self.pending_t, self.pending_r
        done = t <= until
        use = done & (t >= self.start) & (t >= self.t0 + JITTER_AVERAGE_S)
        if use.any():
            self.low = min(self.low, float(r[use].min()))
            self.high = max(self.high, float(r[use].max()))
        self.pending_t, self.pending_r = t[~done], r[~done]

    def result(self) -> float | None:
        return None if self.high < self.low else 0.5 * (self.high - self.low)


class StreamScore:
    """Running tracking metrics of a run (the ``sink`` of ``simulate_tracking``)."""

    def __init__(self, dt: float, voltage_limit: float, position_band: float,
                 heading_band: float, trajectory: Any = None, half_track: float = 0.0) -> None:
        self.limit = voltage_limit
        self.settle = {'x': _Settle(position_band), 'y': _Settle(position_band),
                       'theta': _Settle(heading_band)}
        self.ripple = {s: _Ripple(dt, TRANSIENT_FROM_S) for s in SIDES}
        self.peak_v = dict.fromkeys(SIDES, 0.0)
        self.peak_c = dict.fromkeys(SIDES, 0.0)
        self.saturated = 0
        self.samples = 0
        self.peak_speed = 0.0
        self.t_end = 0.0
        self.coverage = None
        if trajectory is not None:           # a lawn run's trajectory parameters
            from mower_sim.offline.coverage import CoverageMeter
            from mower_control.paths.lawn import plan_lawn
            lawn = trajectory.lawn
            self.coverage = CoverageMeter(plan_lawn(lawn, half_track), lawn.cutting_width,
                                          lawn.robot_width)

    def __call__(self, motor: np.ndarray, kin: np.ndarray) -> None:
        k = {name: kin[:, i] for i, name in enumerate(KIN_COLUMNS)}
        for key, column in (('x', 'x_error'), ('y', 'y_error'), ('theta', 'heading_error')):
            self.settle[key].update(k['t'], k[column])
        if self.coverage is not None:
            self.coverage.update(k['t'], k['x'], k['y'])
        if len(motor):                # an observed chunk may hold tracking samples only
            self._motor(motor)

    def _motor(self, motor: np.ndarray) -> None:
        m = {name: motor[:, i] for i, name in enumerate(MOTOR_COLUMNS)}
        for s in SIDES:
            self.ripple[s].update(m['t'], m[f'voltage_{s}'])
            self.peak_v[s] = max(self.peak_v[s], float(np.abs(m[f'voltage_{s}']).max()))
            self.peak_c[s] = max(self.peak_c[s], float(np.abs(m[f'command_{s}']).max()))
        if self.limit > 0.0:
            self.saturated += int(np.count_nonzero(np.abs(m['command_left']) > self.limit))
            self.saturated += int(np.count_nonzero(np.abs(m['command_right']) > self.limit))
        self.samples += 2 * len(motor)
        self.peak_speed = max(self.peak_speed, float(np.abs(m['speed_left']).max()),
                              float(np.abs(m['speed_right']).max()))
        self.t_end = float(m['t'][-1])

    def summary(self) -> dict[str, Any]:
        for s in SIDES:
            self.ripple[s]._commit(self.t_end - JITTER_AVERAGE_S)
        results = {key: s.result() for key, s in self.settle.items()}
        settle = {key: r[0] for key, r in results.items()}
        out: dict[str, Any] = {
            'settle_time_s': settle,
            'in_band_until_end': all(v is not None for v in settle.values()),
            'max_abs_error_after_settle': {key: r[1] for key, r in results.items()},
            'peak_abs_voltage_V': dict(self.peak_v),
            'peak_command_voltage_V': dict(self.peak_c),
            'transient_ripple_V': {s: self.ripple[s].result() for s in SIDES},
            'saturation_fraction': self.saturated / self.samples if self.samples else 0.0,
            'peak_wheel_speed_rad_s': self.peak_speed,
        }
        if self.coverage is not None:
            out['coverage'] = self.coverage.result()[0]
        return out
