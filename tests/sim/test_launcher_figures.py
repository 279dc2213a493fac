"""What mower-launch says about a run's completeness, from the monitor's traces (no ROS)."""

import numpy as np

from mower_sim.launcher import observed_completeness

P = 1_000_000


def traces(motor_steps, tracking_ticks):
    return {'t': np.asarray(motor_steps, dtype=float) * 1e-3,
            't_kin': np.asarray(tracking_ticks, dtype=float) * 1e-2}


def test_a_lockstep_run_expects_every_step_and_every_tick_of_its_duration():
    whole = observed_completeness(traces(range(2000), range(200)), P, 10, duration=2.0)
    assert whole['missing_motor_samples'] == 0 and whole['observed_fraction'] == 1.0
    late = observed_completeness(traces(range(300, 2000), range(30, 200)), P, 10, 2.0)
    assert late['missing_motor_samples'] == 300 and late['missing_tracking_samples'] == 30
    assert late['expected_motor_samples'] == 2000


def test_a_realtime_run_counts_the_states_the_monitor_lost():
    out = observed_completeness(traces(range(900), range(90)), P, 10, None, lost=100)
    assert out['missing_motor_samples'] == 100 and out['expected_motor_samples'] == 1000
    assert out['missing_tracking_samples'] == 0 and out['observed_fraction'] == 0.9
