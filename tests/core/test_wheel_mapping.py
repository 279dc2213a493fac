"""Differential-drive mapping (7), its inverse, and limits that keep the curvature."""

import numpy as np
import pytest

from mower_control.laws.wheel_mapping import (body_from_wheels, limited_wheel_speeds,
                                              wheels_from_body)

R, L = 0.1, 0.15        # wheel radius and half track [m], Section IV-C


def test_wheel_mapping_inverts_eq_7():
    rng = np.random.default_rng(1)
    for v, w in rng.normal(size=(200, 2)) * [0.5, 3.0]:
        nl, nr = wheels_from_body(v, w, R, L)
        v2, w2 = body_from_wheels(nl, nr, R, L)
        assert (v2, w2) == (pytest.approx(v, abs=1e-12), pytest.approx(w, abs=1e-12))


def test_pure_rotation_turns_the_wheels_opposite_ways():
    nl, nr = wheels_from_body(0.0, 2.0, R, L)
    assert nl == pytest.approx(-nr) and nr == pytest.approx(2.0 * L / R)


@pytest.mark.parametrize('v, w', [(2.0, 1.0), (0.3, 9.0), (-1.5, -4.0), (0.45, 3.9)])
def test_limits_scale_both_wheels_and_keep_the_curvature(v, w):
    v_max, w_max, n_max = 0.5, 4.0, 9.9
    nl, nr, scale = limited_wheel_speeds(v, w, v_max, w_max, n_max, R, L)
    v2, w2 = body_from_wheels(nl, nr, R, L)
    assert abs(v2) <= v_max + 1e-12 and abs(w2) <= w_max + 1e-12
    assert max(abs(nl), abs(nr)) <= n_max + 1e-12
    assert w2 / v2 == pytest.approx(w / v, rel=1e-12)      # same path curvature
    assert 0.0 < scale <= 1.0 and v2 == pytest.approx(scale * v)


def test_no_limit_binds_inside_the_limits_and_zero_means_no_limit():
    assert limited_wheel_speeds(0.2, 0.5, 0.5, 4.0, 9.9, R, L)[2] == 1.0
    assert limited_wheel_speeds(50.0, 80.0, 0.0, 0.0, 0.0, R, L)[2] == 1.0
