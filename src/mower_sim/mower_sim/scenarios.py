"""Run a scenario from its merged configuration and score it (the JSON of ``mower-sim``)."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from mower_control.errors import ParameterError
from mower_control.metrics import speed_summary, tracking_summary
from mower_control.references import build_path
from mower_sim.config import Config, SimSettings
from mower_sim.simulator import (MOTOR_COLUMNS, SINGLE_COLUMNS, TrackingRun, simulate_speed_loop,
                                 simulate_tracking)


@dataclasses.dataclass
class ScenarioResult:
    """Metrics (``summary``, JSON-ready) and the traces they came from."""

    summary: dict[str, Any]
    motor_runs: dict[str, np.ndarray] = dataclasses.field(default_factory=dict)
    tracking: TrackingRun | None = None


def run_scenario(name: str, profile: str, config: Config, progress: bool = False
                 ) -> ScenarioResult:
    """Simulate the scenario described by ``config`` and compute its metrics."""
    settings = config.build('mower_sim')
    if settings.kind == 'calibrate':
        raise ParameterError(f'scenario {name!r} is the calibration run of a robot: mower-launch '
                             f'--scenario {name} --no-plant --record BAG against the robot or '
                             'the hardware emulator, then mower-calibrate BAG')
    if settings.kind == 'motor':
        return _run_motor(name, profile, config, settings)
    return _run_tracking(name, profile, config, settings, progress)


def _run_motor(name: str, profile: str, config: Config,
               settings: SimSettings) -> ScenarioResult:
    base = config.build('left_motor_controller')
    plant = config.build('sim_plant')
    dist = plant.disturbance
    disturbed = dist.step_amplitude != 0.0
    summary: dict[str, Any] = {'scenario': name, 'profile': profile,
                               'duration_s': settings.duration, 'controllers': {}}
    runs = {}
    for law in settings.law_list:
        controller = dataclasses.replace(base, control_law=law)
        rec = simulate_speed_loop(controller, plant, settings.setpoint, settings.duration)
        runs[law] = rec
        col = {c: rec[:, i] for i, c in enumerate(SINGLE_COLUMNS)}
        summary['controllers'][law] = speed_summary(
            col['t'], col['speed'], col['voltage'], col['surface'], settings.setpoint,
            disturbance_time=dist.step_time if disturbed else None,
            recovery_band=settings.recovery_band,
            jitter_window=(settings.jitter_start, settings.jitter_end))
        summary['controllers'][law]['peak_abs_voltage_V'] = float(np.max(np.abs(col['voltage'])))
    return ScenarioResult(summary, motor_runs=runs)


def tracking_duration(config: Config) -> float:
    """Simulated time of a tracking scenario: its ``duration``, else the whole path."""
    settings = config.build('mower_sim')
    if settings.duration > 0:
        return settings.duration
    path = build_path(config.build('trajectory_publisher'))
    if not np.isfinite(path.duration):
        raise ParameterError('mower_sim.duration = 0 but the path never ends (circle): '
                             'set a duration')
    return path.duration


def score_tracking(name: str, profile: str, config: Config, duration: float, t_kin: np.ndarray,
                   x_error: np.ndarray, y_error: np.ndarray, heading_error: np.ndarray,
                   t_motor: np.ndarray, voltage: np.ndarray, command: np.ndarray,
                   speed: np.ndarray) -> dict[str, Any]:
    """The JSON summary of a tracking run from its traces (offline or observed on topics).

    ``voltage``, ``command`` and ``speed`` have shape (N, 2): left and right columns.
    """
    settings = config.build('mower_sim')
    path = build_path(config.build('trajectory_publisher'))
    limit = max(config.build('left_motor_controller').voltage_limit,
                config.build('right_motor_controller').voltage_limit)
    summary = {'scenario': name, 'profile': profile, 'duration_s': float(duration),
               'path_length_m': path.length}
    summary.update(tracking_summary(
        t_kin, x_error, y_error, heading_error, t_motor, voltage, command, speed, limit,
        event_times=path.event_times, position_band=settings.position_band,
        heading_band=settings.heading_band))
    return summary


def _run_tracking(name: str, profile: str, config: Config, settings: SimSettings,
                  progress: bool) -> ScenarioResult:
    duration = tracking_duration(config)
    run = simulate_tracking(config.build('kinematic_controller'),
                            config.build('left_motor_controller'),
                            config.build('right_motor_controller'), config.build('sim_plant'),
                            config.build('trajectory_publisher'), duration, progress)
    m = run.motor

    def cols(*names: str) -> np.ndarray:
        return np.stack([m[:, MOTOR_COLUMNS.index(n)] for n in names], axis=1)
    summary = score_tracking(
        name, profile, config, duration, run.kin_col('t'), run.kin_col('x_error'),
        run.kin_col('y_error'), run.kin_col('heading_error'), run.motor_col('t'),
        cols('voltage_left', 'voltage_right'), cols('command_left', 'command_right'),
        cols('speed_left', 'speed_right'))
    return ScenarioResult(summary, tracking=run)
