"""The robot's own sensing in an offline tracking run: the pose estimator's tick inside the
compiled loop (``estimator_tick``), and the estimator and sensors between compiled calls
(``SensingRun``), as the ``pose_estimator`` node and the simulated plant's sensors run in the
graph (``mower_sim.plant.sensing``)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from mower_control._jit import kernel
from mower_control.estimation import Datum, EstimatorParams
from mower_control.estimation.filter import (OUTPUT_SIZE, FilterConstants, position_std,
                                             smooth_output)
from mower_control.estimation.history import (M_HEAD, history_fix, history_start,
                                              history_tick, new_history)
from mower_sim.offline.columns import RK_FILTER
from mower_sim.plant.plant import P_THETA, P_X, P_Y, PlantConstants, PlantParams, body_rate
from mower_sim.plant.sensing import (STATUS_NO_FIX, STREAM_BIAS, STREAM_GYRO, Gnss, SensorNoise,
                                     bias_walk_per_tick, gyro_bias_step, gyro_reading)

# Rows of the pending-fix array of a sensing run (``SensingRun.fixes``), and its columns.
FIX_ROWS = 8
F_ARRIVAL, F_STAMP, F_STATUS, F_EAST, F_NORTH, F_VAR_E, F_VAR_N, F_COV_EN, F_USED = range(9)
# The sensing run's scalars (``SensingRun.sc``).
SC_ON, SC_BIAS, SC_WALK, SC_GYRO_NOISE, SC_MAX_STD, SC_RESTART, SC_TICK0 = range(7)
# Fix outcomes counted (``SensingRun.counts``): those of PoseEstimator.outcomes, then no_fix.
FIX_COUNT_NAMES = ('accepted', 'gated', 'too_old', 'out_of_order', 'ahead', 'no_fix')


class EstimatorInputs(NamedTuple):
    """The pose estimator of a sensing run: its constants, history (``mower_control.
    estimation.history``) and start; the run's scalars (``SC_*``); the gyro's noise of ticks
    ``SC_TICK0`` on (``white``, ``steps``); the pending fixes (``F_*``), the fix outcomes
    counted and the published pose."""

    constants: FilterConstants
    history: tuple
    s0: np.ndarray
    P0: np.ndarray
    scalars: np.ndarray
    white: np.ndarray
    steps: np.ndarray
    fixes: np.ndarray
    counts: np.ndarray
    pub: np.ndarray


@kernel
def estimator_tick(k: int, t_ns: int, odom_every: int, pc: PlantConstants,
                   plant: np.ndarray, w_l: float, w_r: float, est: EstimatorInputs,
                   record: np.ndarray) -> tuple[float, float, float, float]:
    """The pose estimator's tick ``k // odom_every`` (what the ``pose_estimator`` node does
    at that tick); returns the published pose and the estimate's position standard
    deviation ``(x, y, theta, std)``, and writes the filter's state and covariance into
    ``record`` (the tick's row, from ``RK_FILTER`` on)."""
    fc, hist, s0, P0, sc, white, steps, fixes, counts, pub = est
    i = k // odom_every
    j = i - int(sc[SC_TICK0])
    if i > 0:
        sc[SC_BIAS] = gyro_bias_step(sc[SC_BIAS], sc[SC_WALK], steps[j])
    gyro = gyro_reading(body_rate(pc, plant), sc[SC_BIAS], sc[SC_GYRO_NOISE], white[j])
    stamps, states, covs, inputs, meta, scratch = hist
    if k == 0:
        history_start(fc, stamps, states, covs, inputs, meta, scratch, s0, P0, t_ns, w_l, w_r,
                      gyro, 1.0)
    else:
        history_tick(fc, stamps, states, covs, inputs, meta, scratch, t_ns, w_l, w_r, gyro,
                     1.0)
    for f in range(fixes.shape[0]):
        if fixes[f, F_USED] > 0.5 or fixes[f, F_ARRIVAL] > k:
            continue
        fixes[f, F_USED] = 1.0
        if fixes[f, F_STATUS] == STATUS_NO_FIX:
            counts[5] += 1
            continue
        code, _ = history_fix(fc, stamps, states, covs, inputs, meta, scratch,
                              int(fixes[f, F_STAMP]), fixes[f, F_EAST], fixes[f, F_NORTH],
                              fixes[f, F_VAR_E], fixes[f, F_VAR_N], fixes[f, F_COV_EN])
        counts[code] += 1
    head = meta[M_HEAD]
    smooth_output(fc, pub, states[head], inputs[head, 0], t_ns)
    P = covs[head]
    for i in range(3):
        record[RK_FILTER + i] = states[head, i]
    record[RK_FILTER + 3] = P[0, 0]
    record[RK_FILTER + 4] = P[0, 1]
    record[RK_FILTER + 5] = P[1, 1]
    record[RK_FILTER + 6] = P[0, 2]
    record[RK_FILTER + 7] = P[1, 2]
    record[RK_FILTER + 8] = P[2, 2]
    return pub[0], pub[1], pub[2], position_std(P)


class SensingRun:
    """A sensing run's estimator and sensors between compiled calls (off: placeholders).

    The compiled loop runs the estimator and the gyro; the GNSS fixes are made here, at each
    fix's measurement step, because they pass through latitude and longitude (``pymap3d``)
    as the NavSatFix messages of the graph do: the plant's datum out, the estimator's back.
    """

    def __init__(self, plant: PlantParams, estimator: EstimatorParams | None,
                 max_pose_std: float) -> None:
        p = plant.sensing
        self.on = p.enabled
        est = estimator if estimator is not None else EstimatorParams()
        self.fc = est.constants()
        self.hist = new_history(est.history_ticks if self.on else 4)
        self.s0, self.P0 = est.initial_state()
        self.sc = np.zeros(7)
        self.sc[SC_ON] = 1.0 if self.on else 0.0
        self.sc[SC_BIAS] = p.gyro_bias
        self.sc[SC_WALK] = bias_walk_per_tick(p, plant.kinematic_rate)
        self.sc[SC_GYRO_NOISE] = p.gyro_noise
        self.sc[SC_MAX_STD] = max_pose_std if self.on else 0.0
        self.fixes = np.zeros((FIX_ROWS, 9))
        self.fixes[:, F_USED] = 1.0
        self.counts = np.zeros(len(FIX_COUNT_NAMES), dtype=np.int64)
        self.pub = np.zeros(OUTPUT_SIZE)
        self.every = plant.odom_every
        self.placeholder = np.zeros(1)
        if self.on:
            self.gnss = Gnss(p, plant.motor_rate)
            self.white = SensorNoise(p.seed, STREAM_GYRO)
            self.steps = SensorNoise(p.seed, STREAM_BIAS)
            self.out = Datum(p.datum_latitude, p.datum_longitude, p.datum_altitude)
            self.back = Datum(est.datum_latitude, est.datum_longitude, est.datum_altitude)

    def breaks(self, k0: int, k1: int) -> list[int]:
        """Where a chunk ``[k0, k1)`` is cut: at every fix's measurement step."""
        if not self.on:
            return [k0, k1]
        every = self.gnss.every
        first = (k0 + every - 1) // every * every
        return sorted({k0, k1, *range(first, k1, every)})

    def gyro_noise(self, k0: int, k1: int) -> tuple[np.ndarray, np.ndarray]:
        """The gyro's white noise and bias steps of the ticks in ``[k0, k1)``."""
        if not self.on:
            return self.placeholder, self.placeholder
        tick0 = k0 // self.every
        count = (k1 - 1) // self.every - tick0 + 1
        self.sc[SC_TICK0] = tick0
        return self.white.range(tick0, count), self.steps.range(tick0, count)

    def measure(self, k: int, state: np.ndarray) -> None:
        """At step ``k``, a fix's measurement step: the receiver's message, queued to arrive
        after its latency."""
        if not self.on or k % self.gnss.every:
            return
        fix = self.gnss.measure(k // self.gnss.every, state[P_X], state[P_Y], state[P_THETA])
        east = north = np.nan
        if fix.status != STATUS_NO_FIX:
            lat, lon, alt = self.out.to_geodetic(fix.east, fix.north)
            east, north, _ = self.back.to_local(lat, lon, alt)
        free = np.flatnonzero(self.fixes[:, F_USED] > 0.5)
        if not len(free):
            raise RuntimeError('more fixes in flight than FIX_ROWS: latency too long')
        self.fixes[free[0]] = (fix.arrival_step, fix.stamp, fix.status, east, north,
                               fix.variance, fix.variance, 0.0, 0.0)

    def outcome(self) -> dict[str, int] | None:
        if not self.on:
            return None
        return {name: int(n) for name, n in zip(FIX_COUNT_NAMES, self.counts)}
