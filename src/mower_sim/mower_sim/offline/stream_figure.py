"""What a figure of a streamed run needs, gathered chunk by chunk in memory of fixed size.

A streamed run (``mower-sim run --stream --plot``) keeps no traces, yet its figure shows the
same panels as a whole run's (``reports.scenario_report``): the tracked path, the errors, the
wheel speeds against their setpoints and the voltages against time, and for a lawn the
coverage. ``StreamFigure`` is a ``sink`` of ``simulator.simulate_tracking`` that keeps

- each time trace as its **envelope**: the smallest and the largest value in each of at most
  ``TraceEnvelope.BUCKETS`` buckets of time. When the run outgrows the buckets, neighbours are
  merged and the bucket doubles in length, so a mission of any length holds the same few
  arrays and every excursion (a voltage at the clamp, an error out of its band) stays in the
  picture, however short;
- the tracked path as a polyline thinned to points at least ``BoundedPath.spacing`` apart,
  the spacing doubled (and the points thinned again) whenever they pass ``BoundedPath.POINTS``.

The coverage (mowed area, missed patches) is the ``StreamScore``'s own ``CoverageMeter``,
whose area is bounded by the lawn's outline, not by the mission's length. No plotting here.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from mower_sim.offline.columns import KIN_COLUMNS, MOTOR_COLUMNS

# The traces of a tracking figure, by the record they come from (the names are the
# simulator's columns and ``plot_tracking_traces``'s keys).
KIN_TRACES = ('x_error', 'y_error', 'heading_error', 'desired_heading')
MOTOR_TRACES = ('speed_left', 'speed_right', 'setpoint_left', 'setpoint_right',
                'voltage_left', 'voltage_right')


class TraceEnvelope:
    """The min/max envelope of a few traces sampled at the same times, in fixed memory.

    ``width`` [s] is the first bucket length; ``BUCKETS`` the most buckets kept.
    """

    BUCKETS = 1000

    def __init__(self, names: tuple[str, ...], width: float) -> None:
        if width <= 0.0:
            raise ValueError(f'TraceEnvelope: width must be > 0 s, got {width!r}')
        self.names = names
        self.width = width
        self.t0: float | None = None
        self.low = np.full((self.BUCKETS, len(names)), np.inf)
        self.high = np.full((self.BUCKETS, len(names)), -np.inf)
        self.used = 0                    # buckets touched so far (the last may fill further)
        self.t_last = 0.0

    def update(self, t: np.ndarray, values: np.ndarray) -> None:
        """Take samples: times ``t`` [s] and ``values`` (one column per name)."""
        if len(t) == 0:
            return
        if self.t0 is None:
            self.t0 = float(t[0])
        while (float(t[-1]) - self.t0) / self.width >= self.BUCKETS:
            self._merge()
        index = ((t - self.t0) / self.width).astype(np.int64)
        starts = np.flatnonzero(np.diff(index, prepend=-1))
        buckets = index[starts]
        self.low[buckets] = np.minimum(self.low[buckets],
                                       np.minimum.reduceat(values, starts, axis=0))
        self.high[buckets] = np.maximum(self.high[buckets],
                                        np.maximum.reduceat(values, starts, axis=0))
        self.used = max(self.used, int(buckets[-1]) + 1)
        self.t_last = float(t[-1])

    def _merge(self) -> None:
        """Halve the resolution: bucket k takes buckets 2k and 2k+1."""
        half = self.BUCKETS // 2
        self.low[:half] = np.minimum(self.low[0::2], self.low[1::2])
        self.high[:half] = np.maximum(self.high[0::2], self.high[1::2])
        self.low[half:] = np.inf
        self.high[half:] = -np.inf
        self.used = (self.used + 1) // 2
        self.width *= 2.0

    def traces(self) -> dict[str, np.ndarray]:
        """Each trace as a line through its envelope (the low then the high of each bucket,
        at the bucket's start and middle, the last sample's time at most), with the times
        under ``'t'``."""
        if self.t0 is None:
            return {'t': np.zeros(0), **{n: np.zeros(0) for n in self.names}}
        k = np.arange(self.used)
        filled = np.isfinite(self.low[:self.used, 0])
        k = k[filled]
        t = np.minimum(self.t0 + self.width * np.column_stack([k, k + 0.5]).ravel(),
                       self.t_last)
        out = {'t': t}
        for i, name in enumerate(self.names):
            out[name] = np.column_stack([self.low[k, i], self.high[k, i]]).ravel()
        return out


class BoundedPath:
    """A tracked path thinned to points at least ``spacing`` [m] apart, at most ``points``."""

    POINTS = 20000

    def __init__(self, spacing: float = 0.02, points: int = POINTS) -> None:
        self.spacing = spacing
        self.xy = np.zeros((points, 2))
        self.count = 0

    def update(self, x: np.ndarray, y: np.ndarray) -> None:
        for xk, yk in zip(x, y):          # the points that pass are few: a Python loop
            if not self._far(xk, yk):
                continue
            while self.count == len(self.xy):
                self._thin()              # doubles the spacing: look again
            if self._far(xk, yk):
                self.xy[self.count] = xk, yk
                self.count += 1

    def _far(self, x: float, y: float) -> bool:
        """Whether ``(x, y)`` is at least the spacing from the last point kept."""
        return self.count == 0 or bool(np.hypot(x - self.xy[self.count - 1, 0],
                                                y - self.xy[self.count - 1, 1]) >= self.spacing)

    def _thin(self) -> None:
        """Double the spacing and keep the points that are that far apart."""
        self.spacing *= 2.0
        keep = [0]
        last = self.xy[0]
        for k in range(1, self.count):
            if np.hypot(*(self.xy[k] - last)) >= self.spacing:
                keep.append(k)
                last = self.xy[k]
        self.xy[:len(keep)] = self.xy[keep]
        self.count = len(keep)

    def points(self) -> np.ndarray:
        return self.xy[:self.count].copy()


class StreamFigure:
    """A sink that passes each chunk on to ``score`` (a ``StreamScore``) and gathers the
    figure's traces: the run's figure in memory of fixed size. ``dt``: the motor period [s];
    ``odom_dt``: the tracking period [s]."""

    def __init__(self, score: Any, dt: float, odom_dt: float) -> None:
        self.score = score
        self.kin = TraceEnvelope(KIN_TRACES + ('theta',), odom_dt)
        self.motor = TraceEnvelope(MOTOR_TRACES, dt)
        self.path = BoundedPath()
        self._kin_cols = [KIN_COLUMNS.index(n) for n in KIN_TRACES]
        self._motor_cols = [MOTOR_COLUMNS.index(n) for n in MOTOR_TRACES]
        self._t_kin, self._t_motor = KIN_COLUMNS.index('t'), MOTOR_COLUMNS.index('t')
        self._x, self._y = KIN_COLUMNS.index('x'), KIN_COLUMNS.index('y')

    def __call__(self, motor: np.ndarray, kin: np.ndarray) -> None:
        self.score(motor, kin)
        if len(kin):
            values = kin[:, self._kin_cols]
            # The heading as the topics give it (theta_e = theta - theta_d), so that a chunk
            # observed on them (which carries no theta) draws as the simulator's does.
            values = np.column_stack([values, values[:, 3] + values[:, 2]])
            self.kin.update(kin[:, self._t_kin], values)
            self.path.update(kin[:, self._x], kin[:, self._y])
        if len(motor):
            self.motor.update(motor[:, self._t_motor], motor[:, self._motor_cols])

    def traces(self) -> dict[str, np.ndarray]:
        """The traces under ``plot_tracking_traces``'s names (but the reference path)."""
        kin, motor = self.kin.traces(), self.motor.traces()
        out = {name: kin[name] for name in KIN_TRACES + ('theta',)}
        out['t_kin'] = kin['t']
        out.update({name: motor[name] for name in MOTOR_TRACES})
        out['t'] = motor['t']
        xy = self.path.points()
        out['x'], out['y'] = xy[:, 0], xy[:, 1]
        return out
