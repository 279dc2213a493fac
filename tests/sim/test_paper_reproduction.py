"""The paper's speed-loop numbers (Section IV-A/B, Figs. 9-13), from the ``paper`` profile."""

import pytest

from mower_sim.studies.damping_fit import fit_damping, pi_overshoot
from mower_sim.config.files import load_config
from mower_sim.offline.scenarios import run_scenario

# Paper, Section IV-B: max speed error [rad/s] and recovery time into 0.01 rad/s [s].
PAPER_DISTURBANCE = {'PID': (0.085, 0.826), 'EERL': (0.17, 0.564),
                     'FPRRL': (0.033, 0.241), 'IFPRRL': (0.03, 0.235)}


@pytest.fixture(scope='module')
def disturbance():
    return run_scenario('motor_disturbance', 'paper',
                        load_config('motor_disturbance', 'paper')).summary['controllers']


@pytest.fixture(scope='module')
def step():
    return run_scenario('motor_step', 'paper', load_config('motor_step', 'paper')).summary[
        'controllers']


@pytest.mark.parametrize('law', list(PAPER_DISTURBANCE))
def test_disturbance_error_and_recovery_are_within_10_percent_of_the_paper(disturbance, law):
    error, recovery = PAPER_DISTURBANCE[law]
    assert disturbance[law]['disturbance_max_error_rad_s'] == pytest.approx(error, rel=0.10)
    assert disturbance[law]['recovery_time_s'] == pytest.approx(recovery, rel=0.10)


def test_ifprrl_rejects_the_step_disturbance_best(disturbance):
    others = [law for law in PAPER_DISTURBANCE if law != 'IFPRRL']
    for key in ('disturbance_max_error_rad_s', 'recovery_time_s'):
        assert disturbance['IFPRRL'][key] < min(disturbance[law][key] for law in others)


def test_pi_overshoot_is_the_papers_9_45_percent(step):
    assert step['PID']['overshoot_pct'] == pytest.approx(9.45, abs=0.3)


def test_arrival_and_reaching_times_are_ordered_ifprrl_fprrl_eerl(step):
    for key in ('arrival_time_s', 'reaching_time_s'):
        assert step['IFPRRL'][key] < step['FPRRL'][key] < step['EERL'][key]


@pytest.mark.parametrize('law', ['FPRRL', 'IFPRRL'])
def test_fractional_power_laws_chatter_between_1_and_10_mV(step, law):
    assert 0.001 <= step[law]['jitter_V'] <= 0.01


def test_the_sliding_mode_laws_do_not_overshoot(step):
    for law in ('EERL', 'FPRRL', 'IFPRRL'):
        assert step[law]['overshoot_pct'] < 0.01


def test_the_profiles_damping_is_the_one_fitted_to_the_pi_overshoot():
    fitted = fit_damping()
    assert pi_overshoot(fitted) == pytest.approx(9.45, abs=0.01)
    for profile in ('paper', 'realizable'):
        cfg = load_config('motor_step', profile)
        assert cfg.build('left_motor_controller').model.damping == pytest.approx(fitted,
                                                                                 abs=0.01)
        assert cfg.build('sim_plant').left_motor.damping == pytest.approx(fitted, abs=0.01)


def test_an_overshoot_no_damping_reaches_is_refused_naming_the_option():
    import subprocess
    import sys
    proc = subprocess.run([sys.executable, '-m', 'mower_sim.cli', 'fit-damping',
                           '--overshoot', '90'], capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        'mower-sim: error: overshoot: 90.0 % is outside the [4.036, 10.288] % reached for B '
        'in [0.0, 10.0] N m s/rad']


def test_every_error_the_project_raises_on_purpose_shares_one_base():
    from mower_control.errors import MowerError, ParameterError
    from mower_msgs_py.errors import StartupParameterError
    assert issubclass(ParameterError, MowerError) and issubclass(StartupParameterError, MowerError)
