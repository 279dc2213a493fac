"""The calibration run against the hardware emulator, whose motors differ from the nominal
ones by known amounts: excite, record, identify; then track with the identified model."""

import subprocess

import numpy as np
import pytest

from helpers import OutputWatcher, launch
from node_harness import stop_node
from test_hardware import emulator_executable

from mower_control.laws.motor_model import MotorParams
from mower_sim.calibration.calibrate import held_voltages, main as calibrate, read_calibration
from mower_sim.calibration.identification import identify

# Factors of (resistance, inductance, inertia, emf, torque, damping) of each emulated motor:
# left +20 % inertia, -10 % torque constant, +40 % damping; right other ways.
FACTORS = {'left': (1.0, 1.0, 1.2, 1.0, 0.9, 1.4), 'right': (1.05, 1.0, 0.9, 1.0, 1.05, 0.7)}


def true_motor(factors):
    n = MotorParams()
    keys = ('resistance', 'inductance', 'inertia', 'emf_constant', 'torque_constant', 'damping')
    return MotorParams(**{k: getattr(n, k) * f for k, f in zip(keys, factors)})


def start_emulator(*params: str):
    """The emulator with the motors of ``FACTORS`` and ``params`` (``name:=value``)."""
    import node_harness
    node_harness.executable('sim_plant')          # puts the workspace on AMENT_PREFIX_PATH
    args = [emulator_executable(), '--ros-args']
    for side, f in FACTORS.items():
        args += ['-p', f'{side}_factors:=[{", ".join(repr(float(x)) for x in f)}]']
    for param in params:
        args += ['-p', param]
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    out = OutputWatcher(proc)
    out.wait_for('hardware emulator:', 60)
    return proc, out


def record_calibration(tmp_path, bag):
    """``mower-launch --scenario calibrate --no-plant --record BAG``, as on a robot."""
    _, _, run = launch(tmp_path, '--no-plant', '--scenario', 'calibrate', '--record',
                       str(bag), '--layout', 'processes', check=False)
    assert run.returncode == 0, run.stdout + run.stderr
    assert 'complete: yes' in run.stdout
    return run


def calibrate_the_emulator(tmp_path, *extra):
    """Calibration run against a fresh emulator, then ``mower-calibrate``: (bag, model)."""
    bag = tmp_path / 'calibration'
    proc, out = start_emulator()
    try:
        record_calibration(tmp_path, bag)
    finally:
        assert stop_node(proc) == 0, out.text
    model = tmp_path / 'model.yaml'
    assert calibrate([str(bag), '--out', str(model), *extra]) == 0
    return bag, model


@pytest.fixture(scope='module')
def calibrated(tmp_path_factory):
    """One calibration of the emulator for the tests of this module: (folder, bag, model)."""
    folder = tmp_path_factory.mktemp('calibrated')
    return (folder, *calibrate_the_emulator(folder, '--plot', str(folder / 'fit.png')))


def test_calibrate_record_identify_against_the_emulator_within_5_percent(calibrated):
    tmp_path, bag, model = calibrated
    records = read_calibration(bag)
    for wheel, factors in FACTORS.items():
        truth = true_motor(factors)
        fit = identify(*records[wheel])
        for name in ('a', 'b', 'c'):
            assert getattr(fit, name) == pytest.approx(getattr(truth, name), rel=0.05), \
                (wheel, name, fit, truth)
    import yaml
    doc = yaml.safe_load(model.read_text())
    left = MotorParams(**doc['left_motor_controller']['ros__parameters']['model'])
    assert left.c == pytest.approx(true_motor(FACTORS['left']).c, rel=0.05)
    assert (tmp_path / 'fit.png').stat().st_size > 10_000


def calibration_bag(path):
    """An empty bag with the calibration run's topics, and the message types to fill it."""
    from mower_sim.records.bag import BagWriter, bag_qos, TYPESTORE
    bag = BagWriter(path)
    qos = bag_qos(True, False, False, 10)
    bag.add_topic('/joint_states', 'sensor_msgs/msg/JointState', qos)
    for wheel in ('left', 'right'):
        bag.add_topic(f'/{wheel}_wheel/voltage', 'sensor_msgs/msg/JointState', qos)
    types = TYPESTORE.types
    return (bag, TYPESTORE, types['std_msgs/msg/Header'], types['builtin_interfaces/msg/Time'],
            types['sensor_msgs/msg/JointState'])


def test_a_bag_of_a_robot_standing_still_is_refused_with_the_reason(tmp_path, capsys):
    # A tracking run's bag with the robot held: no voltage answers any sample.
    bag, TYPESTORE, Header, Time, JointState = calibration_bag(tmp_path / 'still')
    for k in range(5000):
        ns = 1_000_000 * k
        header = Header(stamp=Time(sec=ns // 10 ** 9, nanosec=ns % 10 ** 9), frame_id='')
        js = JointState(header=header, name=['left_wheel_joint', 'right_wheel_joint'],
                        position=np.zeros(2), velocity=np.full(2, 1e-4), effort=np.zeros(0))
        bag.write('/joint_states', ns, TYPESTORE.serialize_cdr(js, 'sensor_msgs/msg/JointState'))
        for wheel in ('left', 'right'):
            v = JointState(header=header, name=[f'{wheel}_wheel_joint'], position=np.zeros(0),
                           velocity=np.zeros(0), effort=np.zeros(1))
            bag.write(f'/{wheel}_wheel/voltage', ns,
                      TYPESTORE.serialize_cdr(v, 'sensor_msgs/msg/JointState'))
    bag.close()
    assert calibrate([str(tmp_path / 'still')]) == 2
    err = capsys.readouterr().err
    assert 'refused: no excitation: the voltage spans 0 V' in err


def test_tracking_with_the_identified_model_is_at_least_as_good_as_with_the_nominal(calibrated):
    # The model identified from the emulator's bag, against the nominal one, each driving a
    # plant with the emulator's motors (FACTORS): offline, so that the comparison measures the
    # model. Two realtime runs against the emulator measured the machine instead: in CI the
    # identified run's loop was starved (0.040 rad/s against 0.0094) with a model within 5 %.
    import dataclasses
    from mower_sim.config.files import load_config
    from mower_sim.offline.scenarios import run_scenario
    _, _, model = calibrated
    sets = ['mower_sim.duration=12']
    for side, factors in FACTORS.items():
        for key, value in dataclasses.asdict(true_motor(factors)).items():
            sets.append(f'sim_plant.{side}_motor.{key}={value!r}')
    errors = {}
    for name, files in (('nominal', []), ('identified', [str(model)])):
        run = run_scenario('circle', 'realizable', load_config(
            'circle', 'realizable', params_files=files, sets=sets)).tracking
        late = run.motor_col('t') >= 2.0
        errors[name] = float(np.sqrt(np.mean([np.mean(
            (run.motor_col(f'filtered_{w}') - run.motor_col(f'speed_{w}'))[late] ** 2)
            for w in ('left', 'right')])))
    print('speed error rms [rad/s]:', errors)
    # The speed loop follows its setpoint closer with the model of the motors it drives:
    # measured 0.00083 against 0.0100 rad/s (12x); a calibration that wrote the nominal model
    # back would fail it (its error is the nominal one).
    assert errors['identified'] <= 0.25 * errors['nominal'], errors


def late_answer_bag(path, reports=None):
    """Samples every 1 ms; the answer to sample 1 (2 V) arrives at 2.5 ms, after sample 2.
    ``reports``: per sample, the voltage the driver says it held over the period before."""
    bag, TYPESTORE, Header, Time, JointState = calibration_bag(path)
    ms = 1_000_000

    def header(ns):
        return Header(stamp=Time(sec=0, nanosec=ns), frame_id='')
    answers = {0: (1.0, 0.3), 1: (2.0, 2.5), 2: (3.0, 2.6), 3: (4.0, 3.2)}
    events = [(k * ms, 'j', k) for k in range(4)]
    events += [(int(at * ms), 'v', k) for k, (_, at) in answers.items()]
    for log_time, kind, k in sorted(events):
        if kind == 'j':
            effort = np.zeros(0) if reports is None else np.full(2, reports[k])
            msg = JointState(header=header(k * ms), name=['left_wheel_joint', 'right_wheel_joint'],
                             position=np.zeros(2), velocity=np.full(2, 0.1 * k), effort=effort)
            bag.write('/joint_states', log_time,
                      TYPESTORE.serialize_cdr(msg, 'sensor_msgs/msg/JointState'))
        else:
            for wheel in ('left', 'right'):
                msg = JointState(header=header(k * ms), name=[f'{wheel}_wheel_joint'],
                                 position=np.zeros(0), velocity=np.zeros(0),
                                 effort=np.array([answers[k][0]]))
                bag.write(f'/{wheel}_wheel/voltage', log_time,
                          TYPESTORE.serialize_cdr(msg, 'sensor_msgs/msg/JointState'))
    bag.close()
    return read_calibration(path)['left']


def test_a_voltage_that_arrives_after_the_next_sample_acts_one_period_later(tmp_path):
    speed, voltage, dt = late_answer_bag(tmp_path / 'late')
    assert dt == pytest.approx(1e-3)
    np.testing.assert_allclose(speed, [0.0, 0.1, 0.2, 0.3])
    # Period 1 still runs on 1 V; by the end of period 2 both late answers are in: 3 V.
    np.testing.assert_array_equal(voltage, [1.0, 1.0, 3.0, 4.0])


def test_the_voltage_a_driver_reports_it_applied_overrides_the_receive_times(tmp_path):
    # The driver read the 2 V answer in time after all (it ran late itself, as the recorder
    # could not see); sample k reports the voltage of period k - 1. Period 3 ends with a sample
    # the bag does not hold: its voltage is unknown, not guessed from the receive times.
    speed, voltage, _ = late_answer_bag(tmp_path / 'reported', reports=[0.0, 1.0, 2.0, 3.0])
    np.testing.assert_allclose(speed, [0.0, 0.1, 0.2, 0.3])
    np.testing.assert_array_equal(voltage, [1.0, 2.0, 3.0, np.nan])


def test_lost_reports_are_unknown_unless_a_short_gap_lies_between_equal_ones():
    nan = np.nan
    reported = np.array([1.0, nan, 1.0, nan, nan, 2.0, nan, nan, nan, 2.0, nan, 3.0, nan])
    reconstructed = np.full(len(reported), 7.0)      # what receive times would say
    np.testing.assert_array_equal(
        held_voltages(reconstructed, reported),
        [1.0, 1.0, 1.0, nan, nan, 2.0, nan, nan, nan, 2.0, nan, 3.0, nan])
    # A driver that reports nothing: the reconstruction.
    np.testing.assert_array_equal(held_voltages(reconstructed, np.full(len(reported), nan)),
                                  reconstructed)
