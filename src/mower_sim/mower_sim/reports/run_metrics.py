"""What ``mower-launch`` reports about a run, from what its monitor observed (no rclpy).

- ``observed_completeness``: how much of the run the monitor holds (a run whose metrics rest
  on incomplete data says so and exits 3);
- ``realtime_figures``: the realtime plant's last word on keeping up;
- ``summary_from_traces``: the ``mower-sim`` metrics of the observed traces.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from mower_control.errors import MowerError
from mower_sim.config.files import Config
from mower_sim.plant.realtime import NOT_KEEPING_UP

# Realtime: the monitor must hold at least this fraction of the controller states offered up
# to its last one (it is not part of any barrier there, so a busy machine costs samples).
REALTIME_MIN_OBSERVED = 0.95


# Realtime: the controllers must answer at least this fraction of the encoder samples the
# driver published (the realtime plant holds itself to the same, mower_sim.plant.realtime).
REALTIME_MIN_ANSWERED = 0.95


def observed_completeness(motor_samples: int, tracking_samples: int, period_ns: int,
                          odom_every: int, duration: float | None, lost: int = 0,
                          published: int = 0) -> dict[str, Any]:
    """How much of the run the monitor holds, and how much of it was answered.

    - Lockstep (``duration`` given): every motor step and every odometry tick of the run.
    - Realtime: ``lost``, the controller states up to the last one the monitor holds that it
      does not hold, by their ``sequence`` channel (``TraceSet.states_lost``); ``published``,
      the encoder samples the driver (or plant) published over the same stamps, counted from
      its own ``joint_states`` (``SampleCounter``): those no controller answered are
      ``unanswered_motor_samples``. The tracking samples are not counted (their rate is the
      positioning system's).

    ``expected_motor_samples`` is the source's count, ``motor_samples`` what the monitor
    holds, ``missing_motor_samples`` the difference (unanswered, or lost by the monitor).
    ``observed_fraction`` is the monitor's own share of what the controllers answered.
    """
    held, held_kin = motor_samples, tracking_samples
    unanswered = 0
    if duration is not None:
        steps = int(round(duration * 1e9 / period_ns))
        steps -= steps % odom_every
        expected, expected_kin = steps, steps // odom_every
        answered = expected
        missing, missing_kin = expected - held, expected_kin - held_kin
    else:
        answered = held + lost
        expected = max(published, answered)
        unanswered = expected - answered
        missing, missing_kin = expected - held, 0
    return {'motor_samples': int(held), 'expected_motor_samples': int(expected),
            'missing_motor_samples': int(missing),
            'unanswered_motor_samples': int(unanswered),
            'answered_fraction': answered / expected if expected else 1.0,
            'tracking_samples': int(held_kin),
            'missing_tracking_samples': int(missing_kin),
            'observed_fraction': held / answered if answered else 1.0}


def realtime_figures(monitor: Any) -> dict[str, Any]:
    """What the realtime plant last said on /diagnostics about keeping up."""
    plant = [name for name in monitor.status if name.rsplit('/', 1)[-1] == 'sim_plant']
    if not plant:
        return {'keeping_up': 'unknown', 'problem': 'no diagnostics from sim_plant'}
    _, message, values = monitor.status[plant[0]]
    out: dict[str, Any] = {}
    for key in ('wall_time_s', 'samples_published', 'samples_answered', 'samples_answered_late',
                'samples_unanswered', 'answered_fraction', 'sim_time_slip_s',
                'slip_fraction', 'latency_p50_us', 'latency_p99_us', 'latency_max_us'):
        if key in values:
            out[key] = float(values[key])
    # The plant's figures are over the whole run so far: its last word is the verdict.
    out['keeping_up'] = values.get('keeping_up', 'unknown')
    if message.startswith(NOT_KEEPING_UP):
        out['problem'] = message[len(NOT_KEEPING_UP):]
    if 'sim time slipped' in message:
        out['slip_note'] = message[message.index('sim time slipped'):]
    out['worst_status'] = monitor.worst[plant[0]][1]
    return out


def estimator_figures(monitor: Any) -> dict[str, Any] | None:
    """What the pose estimator last said on /diagnostics (its fix counts, uncertainty, bias
    and slip estimates, its level and message); None for a run without one."""
    names = [name for name in monitor.status if name.rsplit('/', 1)[-1] == 'pose_estimator']
    if not names:
        return None
    level, message, values = monitor.status[names[0]]
    out: dict[str, Any] = {}
    for key, value in values.items():
        try:
            out[key] = float(value)
        except ValueError:
            out[key] = value
    out['message'] = message
    out['worst_status'] = monitor.worst[names[0]][1]
    return out


def summary_from_traces(scenario: str, profile: str, config: Config, duration: float,
                        tr: dict[str, np.ndarray]) -> dict[str, Any]:
    """The ``mower-sim`` JSON summary computed from observed traces.

    Raises
    ------
    MowerError
        If no tracking or no motor sample was observed: there is nothing to score.
    """
    from mower_sim.offline.scenarios import score_tracking
    for key, what in (('t_kin', 'tracking_error'), ('t', 'controller_state')):
        if len(tr[key]) == 0:
            raise MowerError(f'no {what} sample was observed: nothing to score (did the '
                             'kinematic controller get poses and a reference, or abort the '
                             'mission? see its log and /diagnostics)')

    def pair(name: str) -> np.ndarray:
        return np.stack([tr[f'{name}_left'], tr[f'{name}_right']], axis=1)
    summary = score_tracking(scenario, profile, config, duration, tr['t_kin'], tr['x_error'],
                             tr['y_error'], tr['heading_error'], tr['t'], pair('voltage'),
                             pair('command_voltage'), pair('speed'), tr.get('x'), tr.get('y'))
    if 'truth_rows' in tr and len(tr['truth_rows']) and 'x' in tr:
        # Against the truth: at the tracking samples that have a true pose.
        from mower_sim.offline.metrics import settled_since, truth_summary
        rows = tr['truth_rows']
        theta = tr['heading_error'] + tr['desired_heading']
        summary.update(truth_summary(
            tr['t_kin'][rows], tr['x_error'][rows], tr['y_error'][rows],
            tr['heading_error'][rows], tr['x'][rows], tr['y'][rows], theta[rows],
            tr['true_x'], tr['true_y'], tr['true_theta'], settled_since(summary)))
    return summary
