"""Every stripe angle of pi/12 plans on the example lawns, and the L-shaped lawn is mown through
to the end at each, holding every band (``mower-sim sweep-angles``,
mower_sim/studies/angle_sweep.py)."""

import math

import numpy as np
import pytest

from mower_control.paths.lawn import plan_lawn
from mower_sim.config.files import load_config
from mower_sim.offline.bands import SETTLED_BAND
from mower_sim.studies.angle_sweep import one_angle


@pytest.mark.parametrize('step', range(12))
def test_the_l_lawn_is_mown_at_every_stripe_angle_holding_every_band(step):
    # Every angle of pi/12, each whole mission streamed offline. pi/4 was refused ("no way
    # found": the nearest piece next came to a dead end); pi/2 covered 98.94 %, its rings
    # 3.3 mm inside the free space all along its edge (lawn_headland.ring_margin).
    row = one_angle('lawn', 'realizable', [], [], step * math.pi / 12, run=True)
    assert 'refused' not in row
    assert row['mission_complete'] is True and row['in_band_until_end'] is True
    assert row['max_abs_error_after_settle'] <= SETTLED_BAND
    assert row['centre_in_free_space_fraction'] == 1.0
    # Of the area the blade can reach: the plans cover 99.07 ... 99.38 % (2026-12-24).
    assert row['covered_fraction'] >= 0.99
    # Tracked as planned: the mown fraction is the plan's own.
    assert row['covered_fraction'] == pytest.approx(row['planned_covered_fraction'], abs=0.002)


@pytest.mark.parametrize('step', range(12))
def test_the_hectare_plans_at_every_stripe_angle(step):
    trajectory = load_config('lawn_hectare').build('trajectory_publisher')
    import dataclasses
    angle = step * math.pi / 12
    lawn = dataclasses.replace(trajectory.lawn, auto_stripe_angle=False, stripe_angle=angle)
    plan = plan_lawn(lawn, 0.5 * trajectory.track_width)
    stripes = plan.path.segments[np.array(plan.kinds) == 'stripe']
    assert np.allclose(np.mod(stripes[:, 4] - angle + 1e-9, math.pi), 1e-9, atol=1e-6)
    assert plan.unplanned_rings == () and plan.opened_rings == ()


def test_a_sweep_row_says_what_it_falls_short_of():
    from mower_sim.studies.angle_sweep import shortfalls
    good = {'angle_rad': 0.0, 'mission_time_s': 10.0, 'covered_fraction': 0.993,
            'mission_complete': True, 'in_band_until_end': True,
            'centre_in_free_space_fraction': 1.0}
    assert shortfalls(good) == []
    assert shortfalls({'angle_rad': 0.0, 'mission_time_s': 10.0}) == []     # planned only
    assert shortfalls({'angle_rad': 0.0, 'refused': 'no way found'}) == ['no plan']
    bad = dict(good, covered_fraction=0.9894, in_band_until_end=False,
               centre_in_free_space_fraction=0.999, mission_complete=False)
    assert shortfalls(bad) == ['mission not complete', 'a band not held',
                               'the centre left the free space', 'covered 98.94 % < 99 %']
