"""The L-shaped lawn with two keep-out zones, mown offline from start to end: inside the lawn,
clear of the zones, 99 % covered, every tracking band held; bad lawns exit 2 naming the
problem."""

import subprocess
import sys

import numpy as np
import pytest
import shapely

from mower_sim.offline.bands import BANDS, BATTERY_V, MIN_COVERED_FRACTION, SETTLED_BAND
from mower_sim.config.files import load_config
from mower_sim.reports.scenario_report import plot_lawn
from mower_sim.offline.scenarios import lawn_coverage, run_scenario
from oracles import grid_covered_fraction


@pytest.fixture(scope='module')
def mission():
    config = load_config('lawn', 'realizable')
    return run_scenario('lawn', 'realizable', config), config


def test_the_whole_mission_covers_the_lawn_and_keeps_clear(mission):
    result, config = mission
    cov = result.summary['coverage']
    assert cov['covered_fraction'] >= MIN_COVERED_FRACTION
    # The tracked centre never leaves the free space (the lawn shrunk, the zones grown, by
    # half the robot's width plus 0.05 m): the body keeps at least 0.04 m from every wall.
    assert cov['centre_in_free_space_fraction'] == 1.0
    assert cov['body_clearance_min_m'] >= 0.04
    # Checked here without the report's code: every tracked pose against the polygons.
    trajectory = config.build('trajectory_publisher')
    _, plan, _, _ = lawn_coverage(trajectory, np.zeros(1), np.zeros(1), np.zeros(1))
    x, y = result.tracking.kin_col('x'), result.tracking.kin_col('y')
    inflated = [z.buffer(trajectory.lawn.robot_width / 2) for z in plan.keep_outs]
    body_lawn = plan.lawn.buffer(-trajectory.lawn.robot_width / 2)
    assert shapely.contains_xy(body_lawn, x, y).all()
    for zone in inflated:
        assert not shapely.contains_xy(zone, x, y).any()
    assert cov['mission_complete'] is True
    assert cov['mission_time_s'] == result.tracking.path.duration
    # The covered fraction as a grid counted apart from the swept polygons finds it.
    xy = np.column_stack([x, y])[::2]
    assert cov['covered_fraction'] == pytest.approx(
        grid_covered_fraction(plan.mowable, xy, trajectory.lawn.cutting_width), abs=5e-3)
    assert cov['tracked_path_length_m'] == pytest.approx(cov['planned_path_length_m'], rel=0.01)


def test_the_whole_mission_holds_every_tracking_band(mission):
    summary = mission[0].summary
    bands = BANDS['lawn']
    s = summary['settle_time_s']
    assert s['x'] <= bands.settle_x and s['y'] <= bands.settle_y
    assert s['theta'] <= bands.settle_theta
    assert summary['in_band_until_end'] is True
    assert max(summary['max_abs_error_after_settle'].values()) <= SETTLED_BAND
    for side in ('left', 'right'):
        assert summary['transient_ripple_V'][side] <= bands.transient_ripple
        assert summary['voltage_jitter_V'][side] <= bands.jitter
        assert summary['peak_abs_voltage_V'][side] <= BATTERY_V


@pytest.mark.parametrize('centre_x, half_axes', [(7.0, (1.5, 1.5)), (7.0, (2.0, 1.0)),
                                                 (3.0, (1.5, 1.5))],
                         ids=['round', 'oval', 'near_the_edge'])
def test_a_curved_bed_is_mown_round_to_its_edge(centre_x, half_axes, tmp_path):
    # A round bed of 1.5 m radius, or an oval of 4 m x 2 m, drawn as a 64-gon in a 14 m x 10 m
    # lawn and mown offline: its headland rings leave no band of grass round it (with the
    # rings dropped, the round bed's lawn was 97.5 % covered), and the mission holds the bands.
    # The round bed 1.5 m from the west edge too: the rings of the edge and of the bed meet in
    # the corridor between them (its ring was unplanned, 99.42 % covered).
    import yaml
    rx, ry = half_axes
    bed = ', '.join(f'{centre_x + rx * np.cos(2 * np.pi * i / 64):.4f} '
                    f'{5 + ry * np.sin(2 * np.pi * i / 64):.4f}' for i in range(64))
    path = tmp_path / 'bed.yaml'
    path.write_text(yaml.safe_dump({'trajectory_publisher': {'ros__parameters': {'lawn': {
        'boundary': '0 0, 14 0, 14 10, 0 10', 'keep_outs': bed}}}}))
    config = load_config('lawn', 'realizable', [str(path)])
    summary = run_scenario('lawn', 'realizable', config).summary
    cov = summary['coverage']
    assert cov['mission_complete'] is True
    # 0.9966 (round), 0.9956 (oval) and 0.9960 (near the edge) measured.
    assert cov['covered_fraction'] >= 0.995, cov['missed_patches']
    assert cov['unplanned_headland_rings'] == []
    assert cov['centre_in_free_space_fraction'] == 1.0
    assert max(summary['max_abs_error_after_settle'].values()) <= SETTLED_BAND


def colour_pixels(png, rgb) -> float:
    """The share of the image's pixels of colour ``rgb``."""
    from PIL import Image
    pixels = np.asarray(Image.open(png).convert('RGB')).reshape(-1, 3).astype(int)
    return float(np.mean(np.abs(pixels - np.array(rgb)).max(axis=1) <= 3))


def test_the_coverage_figure_draws_what_was_mowed_and_missed(mission, tmp_path):
    # The figure of the whole mission and of its first third, drawn at the same scale (the
    # lawn's outline sets the axes): the mowed colour's pixels grow as the covered fraction,
    # the missed colour's shrink.
    result, config = mission
    run = result.tracking
    trajectory = config.build('trajectory_publisher')
    t, x, y = run.kin_col('t'), run.kin_col('x'), run.kin_col('y')
    third = len(t) // 3
    whole = plot_lawn(trajectory, t, x, y, tmp_path / 'whole.png', 'lawn')
    part = plot_lawn(trajectory, t[:third], x[:third], y[:third], tmp_path / 'part.png', 'lawn')
    mowed = [colour_pixels(tmp_path / f, MOWED_RGB) for f in ('whole.png', 'part.png')]
    missed = [colour_pixels(tmp_path / f, MISSED_RGB) for f in ('whole.png', 'part.png')]
    assert 0.2 < part['covered_fraction'] < 0.6 < whole['covered_fraction']
    assert mowed[0] > 0.12 and missed[1] > 0.12, (mowed, missed)
    assert mowed[1] / mowed[0] == pytest.approx(
        part['covered_fraction'] / whole['covered_fraction'], rel=0.1)
    assert missed[1] > 10 * missed[0], (mowed, missed)


MOWED_RGB = (0xb8, 0xe0, 0xa8)                 # report.plot_lawn's mowed fill
MISSED_RGB = (0xf3, 0xa3, 0xa3)                # its missed fill, #e84848 at alpha 0x80 on white


@pytest.mark.parametrize('setting, message', [
    ('trajectory_publisher.lawn.boundary=0 0, 4 4, 4 0, 0 4', 'self-intersecting boundary'),
    ('trajectory_publisher.lawn.keep_outs=20 20, 21 20, 21 21', 'lies outside the lawn'),
    ('trajectory_publisher.lawn.keep_outs=-1 -1, 11 -1, 11 9, -1 9', 'covers the whole lawn'),
    ('trajectory_publisher.lawn.boundary=0 0, 10 0, 10 0.4, 0 0.4', 'too narrow for one stripe'),
    ('trajectory_publisher.lawn.turn_shape=half_circle', 'lawn.cutting_width'),
    ('trajectory_publisher.lawn.boundary=0 0, 14 0, 14 10, 7.6 10, 7.6 11, 7.8 11, 7.8 12, '
     '6.8 12, 6.8 11, 7 11, 7 10, 0 10', 'the lawn narrows to less than'),
])
def test_each_bad_lawn_exits_2_naming_the_problem(setting, message, tmp_path):
    sets = ['--set', setting]
    if 'boundary=0 0, 10 0, 10 0.4' in setting:
        sets += ['--set', 'trajectory_publisher.lawn.keep_outs=']
    proc = subprocess.run([sys.executable, '-m', 'mower_sim.cli', 'run', 'lawn', *sets,
                           '--json', str(tmp_path / 'out.json')],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert message in proc.stderr and 'Traceback' not in proc.stderr
    assert not (tmp_path / 'out.json').exists()
