"""``mower-sim bench``: what a step costs, how fast the whole detour runs, integrator error."""

from __future__ import annotations

from mower_control.laws.speed_controller import SpeedLawConstants

from mower_control.laws.kinematic_controller import KinematicConstants

from typing import Callable

import os
import time

import numpy as np

from mower_control._jit import compiled_loop
from mower_control.estimation import EstimatorParams, PoseEstimator
from mower_control.estimation.filter import FilterConstants
from mower_control.estimation.history import history_fix, history_tick
from mower_control.laws.kinematic_controller import (KinematicController, kinematic_step,
                                                     new_kinematic_state)
from mower_control.laws.speed_controller import SpeedController, new_state, speed_control_step
from mower_sim.config.files import load_config
from mower_sim.plant.plant import PlantParams, new_work, plant_step
from mower_sim.offline.scenarios import run_scenario


@compiled_loop
def _motor_steps(p: SpeedLawConstants, st: np.ndarray, n: int, dt: float) -> float:
    acc = 0.0
    for k in range(n):
        o = speed_control_step(p, st, 1.0 + 1e-3 * (k % 7), 0.999, 0.0, dt)
        acc += o.voltage
    return acc


@compiled_loop
def _estimator_ticks(c: FilterConstants, hist: tuple, n: int) -> float:
    """``n`` ticks of the pose estimator, a fix 80 ms late every tenth (its replay)."""
    stamps, states, covs, inputs, meta, scratch = hist
    acc = 0.0
    for k in range(n):
        history_tick(c, stamps, states, covs, inputs, meta, scratch, (k + 1) * 10_000_000,
                     1.0, 1.1, 0.05, 1.0)
        if k % 10 == 9 and k > 9:
            history_fix(c, stamps, states, covs, inputs, meta, scratch,
                        (k - 7) * 10_000_000, states[meta[1], 0], states[meta[1], 1], 1e-4,
                        1e-4, 0.0)
        acc += states[meta[1], 0]
    return acc


@compiled_loop
def _kin_steps(p: KinematicConstants, st: np.ndarray, n: int, dt: float) -> float:
    acc = 0.0
    for k in range(n):
        o = kinematic_step(p, st, 1e-3 * k, 0.0, 0.01, 1e-3 * k + 0.05, 0.02, 0.0, 0.1, dt)
        acc += o.left_setpoint
    return acc


def _per_call_us(fn: Callable[[int], object], n: int) -> float:
    fn(10)  # compile / warm up
    t0 = time.perf_counter()
    fn(n)
    return (time.perf_counter() - t0) / n * 1e6


def step_costs(n: int = 200_000) -> dict[str, float]:
    """Microseconds per motor step and per kinematic step, compiled and called from Python."""
    cfg = load_config('detour', 'realizable')
    motor = cfg.build('left_motor_controller')
    kin = cfg.build('kinematic_controller')
    mc, kc = motor.constants(), kin.constants()
    out = {
        'motor_step_compiled_us': _per_call_us(
            lambda m: _motor_steps(mc, new_state(), m, 1e-3), n),
        'kinematic_step_compiled_us': _per_call_us(
            lambda m: _kin_steps(kc, new_kinematic_state(), m, 1e-2), n),
    }
    sc = SpeedController(motor)
    kc_obj = KinematicController(kin)

    def py_motor(m: int) -> None:
        for k in range(m):
            sc.step(1.0, 0.999, 0.0, 1e-3)

    def py_kin(m: int) -> None:
        for k in range(m):
            kc_obj.step(1e-3 * k, 0.0, 0.01, 1e-3 * k + 0.05, 0.02, 0.0, 0.1, 1e-2)
    out['motor_step_python_call_us'] = _per_call_us(py_motor, n // 4)
    out['kinematic_step_python_call_us'] = _per_call_us(py_kin, n // 4)
    out.update(estimator_costs(n))
    return out


def estimator_costs(n: int) -> dict[str, float]:
    """Microseconds per tick of the pose estimator (its fix every tenth tick, 80 ms late, and
    the replay that takes, included), compiled and interpreted as the node runs it."""
    params = EstimatorParams()
    c = params.constants()

    def fresh() -> PoseEstimator:
        est = PoseEstimator(params)
        est.tick(0, 1.0, 1.1, 0.05)
        return est

    def _history() -> tuple:
        est = fresh()
        return (est.stamps, est.states, est.covariances, est.inputs, est.meta, est.scratch)

    def interpreted(m: int) -> None:
        est = fresh()
        for k in range(m):
            est.tick((k + 1) * 10_000_000, 1.0, 1.1, 0.05)
            if k % 10 == 9 and k > 9:
                e = est.estimate()
                est.fix((k - 7) * 10_000_000, e.x, e.y, 1e-4, 1e-4)
    return {'estimator_tick_compiled_us': _per_call_us(
                lambda m: _estimator_ticks(c, _history(), m), n // 4),
            'estimator_tick_python_call_us': _per_call_us(interpreted, n // 40)}


def whole_detour(turn_speed: float = 0.01) -> dict[str, float]:
    """Wall time and real-time factor of the whole detour (one core)."""
    sets = [f'trajectory_publisher.detour.turn_speed={turn_speed}']
    cfg = load_config('detour', 'realizable', sets=sets)
    run_scenario('circle', 'realizable', load_config('circle', 'realizable'))  # warm up
    t0 = time.perf_counter()
    result = run_scenario('detour', 'realizable', cfg)
    wall = time.perf_counter() - t0
    sim = result.summary['duration_s']
    return {'detour_simulated_s': sim, 'detour_wall_s': wall,
            'detour_real_time_factor': sim / wall}


def integrator_error(duration: float = 20.0) -> dict[str, float]:
    """Largest deviation of the 1 ms RK4 plant from 10 substeps, on the same voltage sequence.

    The voltages are those of a realizable circle run, replayed open loop.
    """
    cfg = load_config('circle', 'realizable')
    result = run_scenario('circle', 'realizable', cfg)
    assert result.tracking is not None     # circle is a tracking scenario
    v = result.tracking.motor[:, 1:3]
    plant: PlantParams = cfg.build('sim_plant')
    dt = plant.period_ns * 1e-9
    states = []
    for sub in (1, 10):
        p = PlantParams(**{**plant.__dict__, 'substeps': sub})
        pc, st, work = p.constants(), p.initial_state(), new_work()
        trace = np.empty((len(v), st.size))
        for k in range(len(v)):
            plant_step(pc, st, v[k, 0], v[k, 1], 0.0, 0.0, dt, work)
            trace[k] = st
        states.append(trace)
    diff = np.abs(states[0] - states[1])
    return {'integrator_max_position_error_m': float(diff[:, 4:6].max()),
            'integrator_max_heading_error_rad': float(diff[:, 6].max()),
            'integrator_max_speed_error_rad_s': float(diff[:, [1, 3]].max()),
            'integrator_max_current_error_A': float(diff[:, [0, 2]].max())}


def run_bench() -> dict[str, float | int | str | None]:
    """All figures of ``mower-sim bench``."""
    out: dict[str, float | int | str | None] = {'cpu': os.uname().machine,
                                                'cpus': os.cpu_count()}
    out.update(step_costs())
    out.update(whole_detour())
    out.update(integrator_error())
    return out
