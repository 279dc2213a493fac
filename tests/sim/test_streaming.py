"""A streamed run (``mower-sim run --stream``) scores as the whole run does, and holds one
chunk of samples whatever the mission's length."""

import pytest

from mower_sim.config.files import load_config
from mower_sim.offline.scenarios import run_scenario, run_streaming


def compare(full, streamed, rel):
    for key in ('settle_time_s', 'max_abs_error_after_settle', 'peak_abs_voltage_V',
                'peak_command_voltage_V', 'transient_ripple_V'):
        for side, value in full[key].items():
            assert streamed[key][side] == pytest.approx(value, rel=rel, abs=1e-12), (key, side)
    for key in ('in_band_until_end', 'saturation_fraction', 'peak_wheel_speed_rad_s',
                'path_length_m', 'duration_s'):
        assert streamed[key] == pytest.approx(full[key], rel=1e-12), key


@pytest.mark.parametrize('scenario, sets', [
    ('detour', ['trajectory_publisher.detour.turn_speed=0.1']),
    ('lawn', ['mower_sim.duration=300'])])
def test_a_streamed_run_scores_as_the_whole_run(scenario, sets):
    config = load_config(scenario, 'realizable', sets=sets)
    full = run_scenario(scenario, 'realizable', config).summary
    streamed = run_streaming(scenario, 'realizable', config)
    assert streamed['streamed'] is True and 'voltage_jitter_V' not in streamed
    compare(full, streamed, rel=1e-9)
    if scenario == 'lawn':
        # The same meter over the same blocks: every figure, the missed patches and the
        # plan's fields, to the bit.
        a, b = full['coverage'], streamed['coverage']
        assert b == a and a['missed_patches'] and 'stripe_angle_rad' in a
        assert b['mission_complete'] is a['mission_complete'] is False


def test_a_streamed_run_keeps_no_traces():
    import mower_sim.offline.simulator as sim
    config = load_config('circle', 'realizable', sets=['mower_sim.duration=45'])
    seen = []
    original = sim.simulate_tracking

    def spy(*args, **kwargs):
        def sink(motor, kin):
            seen.append((motor.shape[0], id(motor.base if motor.base is not None else motor)))
            kwargs_sink(motor, kin)
        kwargs_sink = kwargs.pop('sink')
        return original(*args, sink=sink, **kwargs)
    sim_run = sim.simulate_tracking
    try:
        import mower_sim.offline.scenarios as scenarios
        scenarios.simulate_tracking = spy
        run_streaming('circle', 'realizable', config)
    finally:
        scenarios.simulate_tracking = sim_run
    # Chunks of 20 s (the last one shorter), all in the same buffer.
    assert [n for n, _ in seen] == [20000, 20000, 5000]
    assert len({buf for _, buf in seen}) == 1
