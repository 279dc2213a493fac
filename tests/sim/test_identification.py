"""Identification of (18) from voltage and speed: closed-form truths, and refusals."""

import numpy as np
import pytest

from mower_control.excitation import ExcitationParams, excitation_voltage
from mower_control.laws.motor_model import MotorParams
from mower_sim.calibration.identification import (IdentificationError, identify, physical_model,
                                                  pieces, simulate)

DT = 1e-3


def calibration_voltage(p=ExcitationParams()):
    bits = p.bits()
    return np.array([excitation_voltage(p, bits, k * DT) for k in range(int(p.duration / DT))])


def test_the_fit_recovers_a_b_c_of_a_mismatched_motor_and_its_interval_covers_them():
    truth = MotorParams(damping=1.19 * 1.4, inertia=10.1 * 1.2, torque_constant=17.2 * 0.9)
    u = calibration_voltage()
    rng = np.random.default_rng(4)
    y = simulate(truth.a, truth.b, truth.c, u, DT) + 0.005 * rng.standard_normal(len(u))
    fit = identify(y, u, DT)          # starts from the nominal motor, 20-40 % away
    for name, ci in (('a', fit.ci_a), ('b', fit.ci_b), ('c', fit.ci_c)):
        value, true = getattr(fit, name), getattr(truth, name)
        assert abs(value - true) <= ci, (name, value, true, ci)   # 95 % interval
        assert ci / abs(true) < 0.01
    assert fit.rms_residual == pytest.approx(0.005, rel=0.05)      # the noise, nothing else


def test_a_record_that_starts_in_motion_and_misses_samples_identifies_the_same():
    # The recorder matched 2.2 s late (the first step under way) and the best-effort encoder
    # topic lost 10 % of the samples in between.
    truth = MotorParams(damping=1.19 * 0.6, inertia=10.1 * 0.85)
    u = calibration_voltage()
    rng = np.random.default_rng(8)
    y = simulate(truth.a, truth.b, truth.c, u, DT) + 0.005 * rng.standard_normal(len(u))
    y, u = y[2200:].copy(), u[2200:]
    y[rng.random(len(y)) < 0.1] = np.nan
    fit = identify(y, u, DT)
    for name in ('a', 'b', 'c'):
        assert getattr(fit, name) == pytest.approx(getattr(truth, name), rel=0.01)


def test_a_period_of_unknown_voltage_cuts_the_record_after_it():
    nan = np.nan
    # Speed 1 still follows from voltage 0; after period 1 the state is unknown.
    assert pieces(np.array([0.0, nan, 0.0, 0.0, nan, nan, 0.0]), min_length=1) == \
        [(0, 2), (2, 5), (5, 6), (6, 7)]
    assert pieces(np.array([0.0, nan, 0.0, 0.0, nan, nan, 0.0]), min_length=3) == [(2, 5)]


def test_a_record_with_periods_of_unknown_voltage_identifies_the_same():
    # A driver's reports of what it applied lost in bursts (a bag on an overloaded computer):
    # a quarter of the periods unknown, each piece fitted with its own initial state.
    truth = MotorParams(damping=1.19 * 1.4, inertia=10.1 * 1.2, torque_constant=17.2 * 0.9)
    u = calibration_voltage()
    rng = np.random.default_rng(6)
    y = simulate(truth.a, truth.b, truth.c, u, DT) + 0.005 * rng.standard_normal(len(u))
    unknown = u.copy()
    for start in rng.integers(0, len(u) - 60, size=150):
        unknown[start:start + rng.integers(1, 40)] = np.nan
    assert 0.15 < np.mean(np.isnan(unknown)) < 0.35
    y[np.r_[False, np.isnan(unknown[:-1])]] = np.nan     # the sample ending a lost period too
    fit = identify(y, unknown, DT)
    for name in ('a', 'b', 'c'):
        assert getattr(fit, name) == pytest.approx(getattr(truth, name), rel=0.01)
    # Filling the unknown periods with a guess (the voltage before them) ruins the fit.
    held = unknown.copy()
    for k in np.flatnonzero(np.isnan(held)):
        held[k] = held[k - 1]
    with pytest.raises(IdentificationError, match='does not excite the motor enough'):
        identify(y, held, DT)


def test_the_physical_model_reproduces_a_b_c_with_the_given_r_kv_j():
    truth = MotorParams(damping=0.8, inertia=12.0, torque_constant=15.0, inductance=0.025)
    m = physical_model(truth.a, truth.b, truth.c, truth.resistance, truth.emf_constant,
                       truth.inertia)
    for name in ('inductance', 'damping', 'torque_constant'):
        assert getattr(m, name) == pytest.approx(getattr(truth, name), rel=1e-9)
    # J is not identifiable: another J gives other B and k_t but the same a, b, c.
    other = physical_model(truth.a, truth.b, truth.c, truth.resistance, truth.emf_constant,
                           2.0 * truth.inertia)
    assert (other.a, other.b, other.c) == (pytest.approx(truth.a), pytest.approx(truth.b),
                                           pytest.approx(truth.c))
    assert other.damping == pytest.approx(2.0 * truth.damping)


def test_a_record_without_the_fast_part_is_refused_naming_the_loose_parameters():
    # A slow voltage ramp: the electrical pole (about 100 rad/s) is never excited.
    truth = MotorParams()
    u = np.concatenate([np.zeros(500), np.linspace(0.0, 12.0, 8000)])
    rng = np.random.default_rng(5)
    y = simulate(truth.a, truth.b, truth.c, u, DT) + 0.005 * rng.standard_normal(len(u))
    with pytest.raises(IdentificationError, match=r'does not excite the motor enough: 95 % '
                                                  r'intervals .*a \+-'):
        identify(y, u, DT)


@pytest.mark.parametrize('speed, voltage, reason', [
    (np.zeros(2000), np.zeros(2000), r'no excitation: the voltage spans 0 V'),
    (np.full(2000, 1e-3), np.r_[np.zeros(1000), np.full(1000, 12.0)],
     r'no excitation: the wheel speed spans 0 rad/s under 12 V .* blocked'),
])
def test_records_without_excitation_are_refused_with_the_reason(speed, voltage, reason):
    with pytest.raises(IdentificationError, match=reason):
        identify(speed, voltage, DT)


def test_the_sequence_stays_within_the_battery():
    p = ExcitationParams()
    u = calibration_voltage(p)
    assert np.abs(u).max() <= p.voltage_limit and u[:int(p.rest / DT)].max() == 0.0
    with pytest.raises(Exception, match='step_voltage = 30.0 V is above voltage_limit'):
        ExcitationParams(step_voltage=30.0)
