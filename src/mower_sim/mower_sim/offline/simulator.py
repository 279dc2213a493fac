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

from mower_control._jit import compiled_loop
from mower_control.geometry import yaw_round_trip
from mower_control.laws.motor_model import input_gain
from mower_control.laws.kinematic_controller import (KinematicConstants, KinematicParams,
                                                     kinematic_step, new_kinematic_state)
from mower_control.estimation import EstimatorParams
from mower_control.paths.references import ReferencePath, reference_at
from mower_control.paths.trajectory import TrajectoryParams, build_path
from mower_control.laws.speed_controller import (SpeedControllerParams, SpeedLawConstants,
                                                 new_state, speed_control_step)
from mower_sim.plant.disturbances import NoiseSource, disturbance_value
from mower_sim.plant.plant import (D_LOAD_LEFT, D_LOAD_RIGHT, D_NOISE_PERIOD, D_PHASE_LEFT,
                                   D_SINE_AMPLITUDE, D_SINE_FREQUENCY, D_STEP_AMPLITUDE,
                                   D_STEP_TIME, P_I_LEFT, P_I_RIGHT, P_THETA, P_W_LEFT,
                                   P_W_RIGHT, P_X, P_Y, PlantConstants, PlantParams,
                                   disturbance_vector, drive_plant, motor_acceleration,
                                   new_work, noise_index, plant_step)
from mower_sim.offline.columns import (KIN_COLUMNS, MOTOR_COLUMNS, RK_ANGULAR, RK_DESIRED_HEADING,
                                       RK_HEADING_ERROR, RK_LINEAR, RK_SCALE, RK_STD, RK_T,
                                       RK_THETA, RK_TRUE_THETA, RK_TRUE_X, RK_TRUE_Y, RK_X,
                                       RK_X_ERROR, RK_X_REF, RK_Y, RK_YAW_REF, RK_Y_ERROR,
                                       RK_Y_REF, RM_COMMAND_L, RM_COMMAND_R, RM_DIST_L, RM_DIST_R,
                                       RM_ESTIMATE_L, RM_ESTIMATE_R, RM_FILTERED_L, RM_FILTERED_R,
                                       RM_SETPOINT_L, RM_SETPOINT_R, RM_SPEED_L, RM_SPEED_R, RM_T,
                                       RM_VOLTAGE_L, RM_VOLTAGE_R, RS_COMMAND, RS_DIST, RS_ERROR,
                                       RS_ESTIMATE, RS_SETPOINT, RS_SPEED, RS_SURFACE, RS_T,
                                       RS_VOLTAGE, SINGLE_COLUMNS)
from mower_sim.offline.sensing_loop import (SC_MAX_STD, SC_ON, SC_RESTART, EstimatorInputs,
                                            SensingRun, estimator_tick)

NS = 1e-9  # seconds per nanosecond: every time in the loops is ``ns * NS``

# The wheel setpoints of a tracking run (``setp``): those the motor controllers hold, and the
# kinematic controller's newest, which they take from the next plant step on.
S_ACTIVE_LEFT, S_ACTIVE_RIGHT, S_PENDING_LEFT, S_PENDING_RIGHT = range(4)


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
                px, py, ptheta, pstd = estimator_tick(k, t_ns, odom_every, pc, plant, w_l,
                                                      w_r, est, rec_k[row])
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
    sensing = SensingRun(plant, estimator, max_pose_std)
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
