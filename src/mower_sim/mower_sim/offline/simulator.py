"""Offline closed-loop simulator: the node graph's pieces, rates and order, in one process.

Per plant step ``k`` (time ``t_k = k T``, ``T`` = 1 / motor_rate) the loop does what the graph
does, in the graph's order:

1. the plant "publishes" wheel speeds (and true accelerations) at ``t_k``; every
   ``odom_every`` steps also the pose, whose heading travels as a quaternion;
2. on an odometry step, the trajectory publisher's reference at ``t_k`` and the kinematic
   controller turn pose and reference into wheel setpoints. They reach the motor controllers
   after those have answered step ``k`` (one motor period later), so they act from ``k + 1``;
3. each motor controller computes its voltage from the speed at ``t_k``;
4. the plant holds both voltages (plus disturbance ``d(t_k) / c``) over ``[t_k, t_k+1)``.

Time is integer nanoseconds; ``dt`` is formed from it exactly as the nodes form it from
message stamps. The loops are compiled (numba) and run in chunks so progress can be shown.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from typing import Callable, NamedTuple

import numpy as np

from mower_control._jit import compiled_loop, kernel
from mower_control.geometry import yaw_round_trip
from mower_control.laws.motor_model import input_gain
from mower_control.laws.kinematic_controller import (KinematicConstants, KinematicParams,
                                                     kinematic_step, new_kinematic_state)
from mower_control.estimation import Datum, EstimatorParams
from mower_control.estimation.filter import (OUTPUT_SIZE, FilterConstants, position_std,
                                             smooth_output)
from mower_control.estimation.history import (M_HEAD, history_fix, history_start,
                                              history_tick, new_history)
from mower_control.paths.references import ReferencePath, reference_at
from mower_control.paths.trajectory import TrajectoryParams, build_path
from mower_control.laws.speed_controller import (SpeedControllerParams, SpeedLawConstants,
                                                 new_state, speed_control_step)
from mower_sim.plant.disturbances import NoiseSource, disturbance_value
from mower_sim.plant.plant import (D_LOAD_LEFT, D_LOAD_RIGHT, D_NOISE_PERIOD, D_PHASE_LEFT,
                                   D_SINE_AMPLITUDE, D_SINE_FREQUENCY, D_STEP_AMPLITUDE,
                                   D_STEP_TIME, P_I_LEFT, P_I_RIGHT, P_THETA, P_W_LEFT,
                                   P_W_RIGHT, P_X, P_Y, PlantConstants, PlantParams, body_rate,
                                   disturbance_vector, drive_plant, motor_acceleration,
                                   new_work, noise_index, plant_step)
from mower_sim.plant.sensing import (STATUS_NO_FIX, STREAM_BIAS, STREAM_GYRO, Gnss, SensorNoise,
                                     bias_walk_per_tick, gyro_bias_step, gyro_reading)

NS = 1e-9  # seconds per nanosecond: every time in the loops is ``ns * NS``

# Columns of the per-motor-step record (tracking runs).
MOTOR_COLUMNS = ('t', 'voltage_left', 'voltage_right', 'command_left', 'command_right',
                 'speed_left', 'speed_right', 'setpoint_left', 'setpoint_right',
                 'filtered_left', 'filtered_right', 'disturbance_left', 'disturbance_right',
                 'estimate_left', 'estimate_right')
# Columns of the per-odometry-step record (tracking runs).
# ``x, y, theta``: the pose the kinematic controller tracked (the estimator's published pose
# with sensing); ``true_*``: the plant's (the same without sensing); ``position_std``: the
# estimate's [m]; ``filter_*`` and ``var_*``, ``cov_*``: the filter's own state and its
# covariance (zero without sensing).
KIN_COLUMNS = ('t', 'x', 'y', 'theta', 'x_ref', 'y_ref', 'yaw_ref', 'x_error', 'y_error',
               'heading_error', 'desired_heading', 'linear_speed', 'angular_speed',
               'limit_scale', 'true_x', 'true_y', 'true_theta', 'position_std', 'filter_x',
               'filter_y', 'filter_theta', 'var_x', 'cov_xy', 'var_y', 'cov_x_theta',
               'cov_y_theta', 'var_theta')
# Columns of a motor-only run.
SINGLE_COLUMNS = ('t', 'speed', 'voltage', 'command', 'setpoint', 'surface', 'speed_error',
                  'disturbance_estimate', 'disturbance')

# Column numbers by name, for the compiled loops (numba reads module-level ints as constants).
_M = MOTOR_COLUMNS.index
RM_T, RM_VOLTAGE_L, RM_VOLTAGE_R, RM_COMMAND_L, RM_COMMAND_R = (
    _M('t'), _M('voltage_left'), _M('voltage_right'), _M('command_left'), _M('command_right'))
RM_SPEED_L, RM_SPEED_R, RM_SETPOINT_L, RM_SETPOINT_R = (
    _M('speed_left'), _M('speed_right'), _M('setpoint_left'), _M('setpoint_right'))
RM_FILTERED_L, RM_FILTERED_R, RM_DIST_L, RM_DIST_R, RM_ESTIMATE_L, RM_ESTIMATE_R = (
    _M('filtered_left'), _M('filtered_right'), _M('disturbance_left'),
    _M('disturbance_right'), _M('estimate_left'), _M('estimate_right'))
_K = KIN_COLUMNS.index
RK_T, RK_X, RK_Y, RK_THETA, RK_X_REF, RK_Y_REF, RK_YAW_REF = (
    _K('t'), _K('x'), _K('y'), _K('theta'), _K('x_ref'), _K('y_ref'), _K('yaw_ref'))
RK_X_ERROR, RK_Y_ERROR, RK_HEADING_ERROR, RK_DESIRED_HEADING = (
    _K('x_error'), _K('y_error'), _K('heading_error'), _K('desired_heading'))
RK_LINEAR, RK_ANGULAR, RK_SCALE = _K('linear_speed'), _K('angular_speed'), _K('limit_scale')
RK_TRUE_X, RK_TRUE_Y, RK_TRUE_THETA, RK_STD = (_K('true_x'), _K('true_y'), _K('true_theta'),
                                               _K('position_std'))
RK_FILTER = _K('filter_x')          # then filter_y, filter_theta, and the covariance terms
# Rows of the pending-fix array of a sensing run (``_Sensing.fixes``), and its columns.
FIX_ROWS = 8
F_ARRIVAL, F_STAMP, F_STATUS, F_EAST, F_NORTH, F_VAR_E, F_VAR_N, F_COV_EN, F_USED = range(9)
# The sensing run's scalars (``_Sensing.scalars``).
SC_ON, SC_BIAS, SC_WALK, SC_GYRO_NOISE, SC_MAX_STD, SC_RESTART, SC_TICK0 = range(7)
# The wheel setpoints of a tracking run (``setp``): those the motor controllers hold, and the
# kinematic controller's newest, which they take from the next plant step on.
S_ACTIVE_LEFT, S_ACTIVE_RIGHT, S_PENDING_LEFT, S_PENDING_RIGHT = range(4)
# Fix outcomes counted (``_Sensing.counts``): those of PoseEstimator.outcomes, then no_fix.
FIX_COUNT_NAMES = ('accepted', 'gated', 'too_old', 'out_of_order', 'ahead', 'no_fix')
_S = SINGLE_COLUMNS.index
RS_T, RS_SPEED, RS_VOLTAGE, RS_COMMAND, RS_SETPOINT, RS_SURFACE, RS_ERROR, RS_ESTIMATE, RS_DIST = (
    _S('t'), _S('speed'), _S('voltage'), _S('command'), _S('setpoint'), _S('surface'),
    _S('speed_error'), _S('disturbance_estimate'), _S('disturbance'))


@dataclass
class TrackingRun:
    """Recorded traces of a tracking run (``motor``: 1 kHz rows, ``kin``: odometry rows);
    ``fixes``: with sensing, how many GNSS messages the estimator accepted, gated, ...
    (``FIX_COUNT_NAMES``), else None."""

    motor: np.ndarray
    kin: np.ndarray
    path: ReferencePath
    plant: PlantParams
    fixes: dict[str, int] | None = None

    def motor_col(self, name: str) -> np.ndarray:
        return self.motor[:, MOTOR_COLUMNS.index(name)]

    def kin_col(self, name: str) -> np.ndarray:
        return self.kin[:, KIN_COLUMNS.index(name)]


class LoopConstants(NamedTuple):
    """The constants of a tracking run's laws and plant."""

    plant: PlantConstants
    kinematic: KinematicConstants
    left: SpeedLawConstants
    right: SpeedLawConstants


class Drive(NamedTuple):
    """The disturbance of a tracking run: its constants (``mower_sim.plant.plant.D_*``) and
    the noise of both wheels; ``noise_left[i - noise0]`` is noise sample ``i``."""

    dist: np.ndarray
    noise_left: np.ndarray
    noise_right: np.ndarray
    noise0: int


class LoopState(NamedTuple):
    """What a tracking run carries from step to step (updated in place)."""

    plant: np.ndarray        # the plant's state (``P_*``)
    kinematic: np.ndarray    # the kinematic controller's
    left: np.ndarray         # each speed controller's
    right: np.ndarray
    setpoints: np.ndarray    # the wheel setpoints (``S_*``)
    work: np.ndarray         # the plant's scratch


class Records(NamedTuple):
    """Where a tracking run records: step ``k`` in ``motor[k - row0]`` and, on an odometry
    step, in ``kinematic[(k - row0) // odom_every]``."""

    motor: np.ndarray        # MOTOR_COLUMNS
    kinematic: np.ndarray    # KIN_COLUMNS
    row0: int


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
def _estimate(k: int, t_ns: int, odom_every: int, pc: PlantConstants, plant: np.ndarray,
              w_l: float, w_r: float, est: EstimatorInputs,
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


@compiled_loop
def _tracking_chunk(k0: int, k1: int, period_ns: int, odom_every: int, consts: LoopConstants,
                    path: ReferencePath, drive: Drive, state: LoopState, rec: Records,
                    est: EstimatorInputs) -> None:
    """Run plant steps ``k0 .. k1-1`` of a tracking run (``state`` updated in place).

    A whole run records from 0 and draws its noise once; a streamed one reuses chunk-sized
    records and noise.

    With sensing (``SC_ON``) the kinematic controller tracks the pose estimator's estimate,
    as in the graph: at tick ``i`` the estimator gets the wheel speeds and the gyro, then the
    fixes that arrived by this step, in order.
    """
    pc, kc, lc, rc = consts
    segments, phases = path
    dist, noise_l, noise_r, noise0 = drive
    plant, kin, ctl_l, ctl_r, setp, work = state
    rec_m, rec_k, row0 = rec
    sc = est.scalars
    dt = period_ns * NS
    for k in range(k0, k1):
        t_ns = k * period_ns
        t = t_ns * NS
        w_l = plant[P_W_LEFT]
        w_r = plant[P_W_RIGHT]
        acc_l = motor_acceleration(pc.left, plant[P_I_LEFT], w_l, dist[D_LOAD_LEFT])
        acc_r = motor_acceleration(pc.right, plant[P_I_RIGHT], w_r, dist[D_LOAD_RIGHT])
        odom = k % odom_every == 0
        if odom:
            row = (k - row0) // odom_every
            px, py, ptheta, pstd = plant[P_X], plant[P_Y], plant[P_THETA], 0.0
            if sc[SC_ON] > 0.5:
                px, py, ptheta, pstd = _estimate(k, t_ns, odom_every, pc, plant, w_l, w_r, est,
                                                 rec_k[row])
            yaw = yaw_round_trip(ptheta)
            ref = reference_at(segments, phases, t)
            xr, yr, yawr = ref.x, ref.y, ref.yaw
            yawr_rx = yaw_round_trip(yawr)
            kdt = odom_every * period_ns * NS if k > 0 and sc[SC_RESTART] < 0.5 else 0.0
            out = kinematic_step(kc, kin, px, py, yaw, xr, yr, yawr_rx, ref.speed, kdt)
            sc[SC_RESTART] = 0.0
            setp[S_PENDING_LEFT] = out.left_setpoint
            setp[S_PENDING_RIGHT] = out.right_setpoint
            if sc[SC_MAX_STD] > 0.0 and not pstd <= sc[SC_MAX_STD]:
                # The estimate is too uncertain to drive on: zero setpoints and a fresh law
                # when it is back under the bound, as KinematicSupervisor does (which also
                # publishes no tracking_error then; this record keeps the row).
                setp[S_PENDING_LEFT] = 0.0
                setp[S_PENDING_RIGHT] = 0.0
                kin[:] = 0.0
                sc[SC_RESTART] = 1.0
            rec_k[row, RK_T] = t
            rec_k[row, RK_X] = px
            rec_k[row, RK_Y] = py
            rec_k[row, RK_THETA] = ptheta
            rec_k[row, RK_TRUE_X] = plant[P_X]
            rec_k[row, RK_TRUE_Y] = plant[P_Y]
            rec_k[row, RK_TRUE_THETA] = plant[P_THETA]
            rec_k[row, RK_STD] = pstd
            rec_k[row, RK_X_REF] = xr
            rec_k[row, RK_Y_REF] = yr
            rec_k[row, RK_YAW_REF] = yawr
            rec_k[row, RK_X_ERROR] = out.x_error
            rec_k[row, RK_Y_ERROR] = out.y_error
            rec_k[row, RK_HEADING_ERROR] = out.heading_error
            rec_k[row, RK_DESIRED_HEADING] = out.desired_heading
            rec_k[row, RK_LINEAR] = out.linear_speed
            rec_k[row, RK_ANGULAR] = out.angular_speed
            rec_k[row, RK_SCALE] = out.limit_scale
        mdt = dt if k > 0 else 0.0
        sp_l = setp[S_ACTIVE_LEFT]
        sp_r = setp[S_ACTIVE_RIGHT]
        o_l = speed_control_step(lc, ctl_l, sp_l, w_l, acc_l, mdt)
        o_r = speed_control_step(rc, ctl_r, sp_r, w_r, acc_r, mdt)
        if odom:
            setp[S_ACTIVE_LEFT] = setp[S_PENDING_LEFT]
            setp[S_ACTIVE_RIGHT] = setp[S_PENDING_RIGHT]
        ni = noise_index(t, dist[D_NOISE_PERIOD]) - noise0
        d_l, d_r = drive_plant(pc, plant, dist, t, o_l.voltage, o_r.voltage, noise_l[ni],
                               noise_r[ni], dt, work)
        m = k - row0
        rec_m[m, RM_T] = t
        rec_m[m, RM_VOLTAGE_L] = o_l.voltage
        rec_m[m, RM_VOLTAGE_R] = o_r.voltage
        rec_m[m, RM_COMMAND_L] = o_l.command_voltage
        rec_m[m, RM_COMMAND_R] = o_r.command_voltage
        rec_m[m, RM_SPEED_L] = w_l
        rec_m[m, RM_SPEED_R] = w_r
        rec_m[m, RM_SETPOINT_L] = sp_l
        rec_m[m, RM_SETPOINT_R] = sp_r
        rec_m[m, RM_FILTERED_L] = o_l.setpoint
        rec_m[m, RM_FILTERED_R] = o_r.setpoint
        rec_m[m, RM_DIST_L] = d_l
        rec_m[m, RM_DIST_R] = d_r
        rec_m[m, RM_ESTIMATE_L] = o_l.disturbance_estimate
        rec_m[m, RM_ESTIMATE_R] = o_r.disturbance_estimate


@compiled_loop
def _motor_chunk(k0: int, k1: int, period_ns: int, pc: PlantConstants, lc: SpeedLawConstants,
                 setpoint: float, dist: np.ndarray, noise_l: np.ndarray, plant: np.ndarray,
                 ctl: np.ndarray, work: np.ndarray, rec: np.ndarray) -> None:
    """Run a single speed loop: both wheels get the same voltage, the left one is recorded."""
    dt = period_ns * NS
    c_left = input_gain(pc.left)
    for k in range(k0, k1):
        t = k * period_ns * NS
        w = plant[P_W_LEFT]
        acc = motor_acceleration(pc.left, plant[P_I_LEFT], w, dist[D_LOAD_LEFT])
        o = speed_control_step(lc, ctl, setpoint, w, acc, dt if k > 0 else 0.0)
        ni = noise_index(t, dist[D_NOISE_PERIOD])
        d = disturbance_value(t, dist[D_STEP_TIME], dist[D_STEP_AMPLITUDE],
                              dist[D_SINE_AMPLITUDE], dist[D_SINE_FREQUENCY], dist[D_PHASE_LEFT],
                              noise_l[ni])
        rec[k, RS_T] = t
        rec[k, RS_SPEED] = w
        rec[k, RS_VOLTAGE] = o.voltage
        rec[k, RS_COMMAND] = o.command_voltage
        rec[k, RS_SETPOINT] = o.setpoint
        rec[k, RS_SURFACE] = o.surface
        rec[k, RS_ERROR] = o.speed_error
        rec[k, RS_ESTIMATE] = o.disturbance_estimate
        rec[k, RS_DIST] = d
        v = o.voltage + d / c_left
        plant_step(pc, plant, v, v, dist[D_LOAD_LEFT], dist[D_LOAD_LEFT], dt, work)


def _noise(plant: PlantParams, duration: float, wheel: int) -> np.ndarray:
    count = int(duration / plant.disturbance.noise_period) + 2
    return NoiseSource(plant.disturbance, wheel).samples(count)


class _Progress:
    """Progress of a long run on stderr (only when it takes more than a moment)."""

    def __init__(self, label: str, total: float, enabled: bool) -> None:
        self.label, self.total, self.enabled = label, total, enabled
        self.start = time.monotonic()

    def update(self, done: float) -> None:
        if self.enabled and time.monotonic() - self.start > 2.0:
            sys.stderr.write(f'\r{self.label}: {done:8.1f} / {self.total:.1f} s simulated')
            sys.stderr.flush()

    def close(self) -> None:
        if self.enabled and time.monotonic() - self.start > 2.0:
            sys.stderr.write('\n')


CHUNK_S = 20.0  # simulated seconds per compiled call


class _Sensing:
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


def simulate_tracking(kinematic: KinematicParams, left: SpeedControllerParams,
                      right: SpeedControllerParams, plant: PlantParams,
                      trajectory: TrajectoryParams, duration: float,
                      progress: bool = False,
                      sink: Callable[[np.ndarray, np.ndarray], None] | None = None,
                      estimator: EstimatorParams | None = None,
                      max_pose_std: float = 0.0) -> TrackingRun:
    """Simulate the whole cascade for ``duration`` seconds (or until the mission ends).

    With ``plant.sensing.enabled`` the controllers track the pose ``estimator``'s estimate
    of the simulated GNSS and gyro (``mower_sim.plant.sensing``), and a pose whose position
    standard deviation exceeds ``max_pose_std`` [m] (the kinematic controller's bound; 0 =
    none) gives zero setpoints.

    Without ``sink`` every step is recorded and returned. With it the run is streamed:
    ``sink(motor_rows, kin_rows)`` gets each chunk of ``CHUNK_S`` simulated seconds in
    reused buffers (copy what you keep), the noise is drawn chunk by chunk, and the memory
    stays that of one chunk however long the mission (the returned run holds no rows).
    """
    path = build_path(trajectory, (plant.initial_x, plant.initial_y))
    period_ns = plant.period_ns
    every = plant.odom_every
    steps = int(round(duration * 1e9 / period_ns))
    steps -= steps % every
    chunk = max(every, int(CHUNK_S * 1e9 / period_ns) // every * every)
    rows = steps if sink is None else min(steps, chunk)
    rec_m = np.zeros((rows, len(MOTOR_COLUMNS)))
    rec_k = np.zeros((rows // every, len(KIN_COLUMNS)))
    state = plant.initial_state()
    kin, ctl_l, ctl_r = new_kinematic_state(), new_state(), new_state()
    setp = np.zeros(4)
    work = new_work()
    dist = disturbance_vector(plant)
    sources = NoiseSource(plant.disturbance, 0), NoiseSource(plant.disturbance, 1)
    noise_period = plant.disturbance.noise_period
    if sink is None:
        noise_l, noise_r = _noise(plant, duration, 0), _noise(plant, duration, 1)
    # The motor controllers' setpoint period, formed as the motor-controller nodes form it.
    setpoint_period = 1.0 / plant.kinematic_rate
    pc, kc = plant.constants(), kinematic.constants()
    lc, rc = left.constants(setpoint_period), right.constants(setpoint_period)
    consts = LoopConstants(pc, kc, lc, rc)
    loop = LoopState(state, kin, ctl_l, ctl_r, setp, work)
    sensing = _Sensing(plant, estimator, max_pose_std)
    bar = _Progress('simulating', duration, progress)
    for k0 in range(0, steps, chunk):
        k1 = min(steps, k0 + chunk)
        row0 = noise0 = 0
        if sink is not None:
            row0 = k0
            noise0 = int(k0 * period_ns * NS / noise_period + 1e-9)
            count = int(k1 * period_ns * NS / noise_period + 1e-9) + 2 - noise0
            noise_l = sources[0].range(noise0, count)
            noise_r = sources[1].range(noise0, count)
        cuts = sensing.breaks(k0, k1)
        for a, b in zip(cuts[:-1], cuts[1:]):
            sensing.measure(a, state)
            white, walk = sensing.gyro_noise(a, b)
            est = EstimatorInputs(sensing.fc, sensing.hist, sensing.s0, sensing.P0,
                                  sensing.sc, white, walk, sensing.fixes, sensing.counts,
                                  sensing.pub)
            _tracking_chunk(a, b, period_ns, every, consts, path,
                            Drive(dist, noise_l, noise_r, noise0), loop,
                            Records(rec_m, rec_k, row0), est)
        if sink is not None:
            sink(rec_m[:k1 - k0], rec_k[:(k1 - k0) // every])
        bar.update(k1 * period_ns * NS)
    bar.close()
    if sink is not None:
        rec_m, rec_k = rec_m[:0], rec_k[:0]
    return TrackingRun(rec_m, rec_k, path, plant, sensing.outcome())


def simulate_speed_loop(controller: SpeedControllerParams, plant: PlantParams,
                        setpoint: float, duration: float) -> np.ndarray:
    """Simulate one speed loop tracking a constant ``setpoint`` [rad/s] from rest.

    Returns the ``SINGLE_COLUMNS`` record, one row per motor step.
    """
    period_ns = plant.period_ns
    steps = int(round(duration * 1e9 / period_ns))
    rec = np.zeros((steps, len(SINGLE_COLUMNS)))
    _motor_chunk(0, steps, period_ns, plant.constants(), controller.constants(), setpoint,
                 disturbance_vector(plant), _noise(plant, duration, 0),
                 plant.initial_state(), new_state(), new_work(), rec)
    return rec
