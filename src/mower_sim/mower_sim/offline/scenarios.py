"""Run a scenario from its merged configuration and score it (the JSON of ``mower-sim``)."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from mower_control.errors import ParameterError
from mower_sim.offline.metrics import settled_since, speed_summary, tracking_summary, truth_summary
from mower_control.paths.trajectory import build_path
from mower_sim.config.files import Config, SimSettings, sensing_enabled
from mower_sim.offline.columns import MOTOR_COLUMNS, SINGLE_COLUMNS
from mower_sim.offline.simulator import TrackingRun, simulate_speed_loop, simulate_tracking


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
    path = scenario_path(config)
    if not np.isfinite(path.duration):
        raise ParameterError('mower_sim.duration = 0 but the path never ends (circle): '
                             'set a duration')
    return path.duration


def scenario_path(config: Config) -> Any:
    """The reference of a tracking scenario (an external plan from the plant's start)."""
    plant = config.build('sim_plant')
    return build_path(config.build('trajectory_publisher'), (plant.initial_x, plant.initial_y))


def path_lengths(path: Any, duration: float) -> dict[str, float | None]:
    """``path_length_m``: the path the reference covered in the run's ``duration`` (all of it
    for a complete run); ``planned_path_length_m``: the whole path (None: endless, or a plan
    that came on the plan topic)."""
    if path is None:
        return {'path_length_m': None, 'planned_path_length_m': None}
    return {'path_length_m': path.distance_at(duration),
            'planned_path_length_m': path.length if np.isfinite(path.length) else None}


def score_tracking(name: str, profile: str, config: Config, duration: float, t_kin: np.ndarray,
                   x_error: np.ndarray, y_error: np.ndarray, heading_error: np.ndarray,
                   t_motor: np.ndarray, voltage: np.ndarray, command: np.ndarray,
                   speed: np.ndarray, x: np.ndarray | None = None,
                   y: np.ndarray | None = None,
                   truth: dict[str, np.ndarray] | None = None) -> dict[str, Any]:
    """The JSON summary of a tracking run from its traces (offline or observed on topics).

    ``voltage``, ``command`` and ``speed`` have shape (N, 2): left and right columns; ``x``
    and ``y`` (the tracked pose, with ``t_kin``) give a lawn run its coverage report.
    ``truth``: where the run has a true pose, ``theta`` (the tracked heading) and
    ``true_x``, ``true_y``, ``true_theta`` at the ``t_kin`` times: the errors against the
    truth are added (``metrics.truth_summary``).
    """
    settings = config.build('mower_sim')
    trajectory = config.build('trajectory_publisher')
    # Plans that came on the plan topic are not in the configuration: such a run is scored
    # without the path's events (its junctions) and length.
    path = None if trajectory.path == 'path' and not trajectory.plan.file else \
        scenario_path(config)
    limit = max(config.build('left_motor_controller').voltage_limit,
                config.build('right_motor_controller').voltage_limit)
    # The path's length up to the run's end: the whole path for a complete run.
    summary: dict[str, Any] = {'scenario': name, 'profile': profile,
                               'duration_s': float(duration), **path_lengths(path, duration)}
    summary.update(tracking_summary(
        t_kin, x_error, y_error, heading_error, t_motor, voltage, command, speed, limit,
        event_times=path.event_times if path is not None else (),
        position_band=settings.position_band, heading_band=settings.heading_band))
    if truth is not None and x is not None and y is not None:
        summary.update(truth_summary(t_kin, x_error, y_error, heading_error, x, y,
                                     truth['theta'], truth['true_x'], truth['true_y'],
                                     truth['true_theta'], settled_since(summary)))
    if trajectory.path == 'lawn' and x is not None and y is not None and len(x):
        summary['coverage'] = lawn_coverage(trajectory, t_kin, x, y)[0]
    return summary


def lawn_coverage(trajectory: Any, t: np.ndarray, x: np.ndarray, y: np.ndarray
                  ) -> tuple[dict[str, Any], Any, Any, Any]:
    """Coverage figures of a lawn run, and the plan, mowed and missed areas (the figure): the
    samples through the streamed run's ``CoverageMeter``, so whole and streamed agree."""
    from mower_sim.offline.coverage import CoverageMeter
    from mower_control.paths.lawn import plan_lawn
    lawn = trajectory.lawn
    plan = plan_lawn(lawn, 0.5 * trajectory.track_width)
    meter = CoverageMeter(plan, lawn.cutting_width, lawn.robot_width)
    meter.update(np.asarray(t), np.asarray(x), np.asarray(y))
    figures, mowed, missed = meter.result()
    return figures, plan, mowed, missed


def run_streaming(name: str, profile: str, config: Config, progress: bool = False
                  ) -> dict[str, Any]:
    """A tracking scenario streamed (``streaming.StreamScore``): the memory of one chunk
    for a mission of any length; the metrics that need the whole run are left out."""
    return _stream(name, profile, config, progress, figure=False)[0]


def run_streaming_figure(name: str, profile: str, config: Config, progress: bool = False
                         ) -> tuple[dict[str, Any], Any, Any]:
    """``run_streaming`` that also gathers the run's figure in memory of fixed size
    (``stream_figure.StreamFigure``): ``(summary, figure, path)``, the path the reference
    followed."""
    return _stream(name, profile, config, progress, figure=True)


def _stream(name: str, profile: str, config: Config, progress: bool, figure: bool
            ) -> tuple[dict[str, Any], Any, Any]:
    from mower_sim.offline.stream_figure import StreamFigure
    settings = config.build('mower_sim')
    if settings.kind != 'tracking':
        raise ParameterError(f'scenario {name!r} is not a tracking run: --stream streams '
                             'tracking runs only')
    duration = tracking_duration(config)
    plant = config.build('sim_plant')
    trajectory = config.build('trajectory_publisher')
    score = stream_score(config)
    sink = StreamFigure(score, plant.period_ns * 1e-9,
                        plant.period_ns * plant.odom_every * 1e-9) if figure else score
    run = simulate_tracking(config.build('kinematic_controller'),
                            config.build('left_motor_controller'),
                            config.build('right_motor_controller'), plant, trajectory,
                            duration, progress, sink=sink, **estimation(config))
    summary = streamed_summary(name, profile, duration, run.path, score)
    return summary, sink if figure else None, run.path


def stream_score(config: Config) -> Any:
    """The ``streaming.StreamScore`` of a tracking run of ``config``: what ``mower-sim run
    --stream`` and ``mower-launch --stream`` score with."""
    from mower_sim.offline.streaming import StreamScore
    settings = config.build('mower_sim')
    plant = config.build('sim_plant')
    trajectory = config.build('trajectory_publisher')
    limit = max(config.build('left_motor_controller').voltage_limit,
                config.build('right_motor_controller').voltage_limit)
    return StreamScore(plant.period_ns * 1e-9, limit, settings.position_band,
                       settings.heading_band, trajectory if trajectory.path == 'lawn' else None,
                       0.5 * trajectory.track_width)


def streamed_summary(name: str, profile: str, duration: float, path: Any,
                     score: Any) -> dict[str, Any]:
    """The summary of a streamed run: its identity, the path's length, the score's."""
    summary = {'scenario': name, 'profile': profile, 'duration_s': float(duration),
               **path_lengths(path, duration), 'streamed': True}
    summary.update(score.summary())
    return summary


def estimation(config: Config) -> dict[str, Any]:
    """``simulate_tracking``'s estimator arguments: the pose estimator and the kinematic
    controller's bound on its uncertainty, with sensing; none without."""
    if not sensing_enabled(config):
        return {}
    return {'estimator': config.build('pose_estimator'),
            'max_pose_std': config.build_settings('kinematic_controller').max_pose_std}


def _truth(run: TrackingRun) -> dict[str, np.ndarray]:
    """The true pose of an offline run and the tracked heading as the graph's observers know
    them (the true heading through a quaternion, as on ground_truth/odom; ``theta =
    heading_error + desired_heading``, from tracking_error), so the figures against the
    truth are the same bits offline and from the topics."""
    from mower_control.geometry import yaw_round_trip
    out = {k: run.kin_col(k) for k in ('true_x', 'true_y')}
    # The true heading as ground_truth/odom carries it (a quaternion).
    out['true_theta'] = np.array([yaw_round_trip(float(a)) for a in run.kin_col('true_theta')])
    out['theta'] = run.kin_col('heading_error') + run.kin_col('desired_heading')
    return out


def _run_tracking(name: str, profile: str, config: Config, settings: SimSettings,
                  progress: bool) -> ScenarioResult:
    duration = tracking_duration(config)
    run = simulate_tracking(config.build('kinematic_controller'),
                            config.build('left_motor_controller'),
                            config.build('right_motor_controller'), config.build('sim_plant'),
                            config.build('trajectory_publisher'), duration, progress,
                            **estimation(config))
    m = run.motor

    def cols(*names: str) -> np.ndarray:
        return np.stack([m[:, MOTOR_COLUMNS.index(n)] for n in names], axis=1)
    summary = score_tracking(
        name, profile, config, duration, run.kin_col('t'), run.kin_col('x_error'),
        run.kin_col('y_error'), run.kin_col('heading_error'), run.motor_col('t'),
        cols('voltage_left', 'voltage_right'), cols('command_left', 'command_right'),
        cols('speed_left', 'speed_right'), run.kin_col('x'), run.kin_col('y'),
        truth=_truth(run) if run.fixes is not None else None)
    if run.fixes is not None:
        summary['gnss_fixes'] = run.fixes
    return ScenarioResult(summary, tracking=run)
