"""Motor controller fail-safes, node by node: what was sent, what came out.

Each test starts a real ``left_motor_controller`` process (realtime settings: newest input,
wall-clock watchdog on) and drives it from a probe node: encoder samples on ``joint_states``,
setpoints on ``wheel_speed_setpoints``, ``e_stop``; it reads ``left_wheel/voltage`` and
``/diagnostics``.
"""

import math

import pytest
from std_msgs.msg import Bool, Empty
from std_srvs.srv import Trigger

from mower_control.laws.speed_controller import SpeedController
from mower_msgs_py import convert, topics
from mower_msgs_py.levels import Level
from mower_msgs_py.nodes.diagnostics import ERROR, WARN
from mower_msgs_py.nodes.qos import profile
from mower_sim.config.files import load_config

from node_harness import running_node, values

MS = 1_000_000                      # one motor period [ns]
NAME = '/left_motor_controller'


@pytest.fixture
def motor(tmp_path, request):
    with running_node(tmp_path, 'left_motor_controller', getattr(request, 'param', {}),
                      'left wheel', lambda p: (p.joints, p.setpoints)) as probe:
        yield probe


def drive(probe, start_ms, count, setpoint=3.0, speed=1.0, fresh_setpoints=True):
    """Send ``count`` samples, one per ms of stamps, with fresh setpoints every 10 ms."""
    answers = []
    for k in range(start_ms, start_ms + count):
        if fresh_setpoints and k % 10 == 0:
            probe.setpoint(k * MS, setpoint)
        answers.append(probe.sample(k * MS, speed))
    return answers


@pytest.mark.parametrize('motor', [{'feedback_timeout': 0.0}], indirect=True)
def test_stale_setpoint_gives_exactly_zero_volts_and_a_warning(motor):
    # Setpoint 3 rad/s at t = 0, then only encoder samples for 350 ms of stamps.
    motor.setpoint(0, 3.0, wait=True)
    answers = drive(motor, 1, 350, fresh_setpoints=False)
    assert all(a is not None for a in answers)
    assert all(a != 0.0 for a in answers[:249])         # fresh: the law drives the wheel
    assert all(a == 0.0 for a in answers[250:])         # older than 0.25 s: exactly 0 V
    status = motor.wait_status(NAME, lambda s: 'setpoint stale' in s.message)
    assert Level.of(status.level) == WARN                            # WARN


def test_lost_feedback_publishes_zero_volts_and_the_observer_restarts_on_resume(motor):
    drive(motor, 0, 50)
    n = len(motor.voltages)
    motor.spin(0.3)                                     # no encoder sample for 300 ms
    assert motor.voltages[n:] and motor.voltages[-1][1] == 0.0
    status = motor.wait_status(NAME, lambda s: 'no encoder samples' in s.message)
    assert Level.of(status.level) == ERROR                            # ERROR
    # Resumed: the first answer is that of a freshly started law (observer re-initialised).
    motor.setpoint(60 * MS, 2.0, wait=True)
    first = motor.sample(61 * MS, 0.5)
    law = load_config('circle', 'realizable').build('left_motor_controller')
    assert first == SpeedController(law).step(2.0, 0.5, 0.0, 0.0)[0]


@pytest.mark.parametrize('motor', [{'setpoint_timeout': 0.0, 'feedback_timeout': 0.0}],
                         indirect=True)
def test_timeouts_of_zero_disable_them(motor):
    motor.setpoint(0, 3.0, wait=True)
    answers = drive(motor, 1, 400, fresh_setpoints=False)
    assert all(a != 0.0 for a in answers)               # a 0.4 s old setpoint still acts
    n = len(motor.voltages)
    motor.spin(0.3)
    assert len(motor.voltages) == n                     # no watchdog 0 V either


NO_WATCHDOG = [{'feedback_timeout': 0.0}]    # the refusal alone, not the silence after it


@pytest.mark.parametrize('motor', NO_WATCHDOG, indirect=True)
@pytest.mark.parametrize('bad, reason', [(math.nan, 'non_finite'), (math.inf, 'non_finite'),
                                         (1000.0, 'implausible')])
def test_a_non_finite_or_impossible_speed_is_refused_and_the_last_output_repeated(motor, bad,
                                                                                  reason):
    good = drive(motor, 0, 30)
    answer = motor.sample(30 * MS, bad)
    assert answer == good[-1] and math.isfinite(answer)  # last safe output, never NaN
    status = motor.wait_status(NAME, lambda s: f'refused_{reason}' in values(s))
    assert values(status)[f'refused_{reason}'] == '1' and Level.of(status.level) == WARN


@pytest.mark.parametrize('motor', NO_WATCHDOG, indirect=True)
def test_a_sample_stamped_backwards_is_refused_and_not_answered(motor):
    drive(motor, 0, 30)
    before = len(motor.voltages)
    motor.joints.publish(convert.wheel_joint_states(10 * MS, (0.0, 0.0), (1.0, 0.0)))
    status = motor.wait_status(NAME, lambda s: 'refused_stamp_backwards' in values(s))
    assert values(status)['refused_stamp_backwards'] == '1'
    # It was taken (and counted); an answer to it would come on the voltage topic before the
    # answer to the next good sample: none came.
    assert motor.sample(30 * MS, 1.0) is not None
    assert 10 * MS not in [s for s, _ in motor.voltages[before:]]


@pytest.mark.parametrize('motor', NO_WATCHDOG, indirect=True)
def test_a_long_gap_is_refused_and_the_law_restarts(motor):
    drive(motor, 0, 30)
    motor.sample(530 * MS, 1.0, timeout=0.5)            # 500 periods later: refused
    status = motor.wait_status(NAME, lambda s: 'refused_dt_too_long' in values(s))
    assert values(status)['refused_dt_too_long'] == '1'
    motor.setpoint(530 * MS, 2.0, wait=True)
    first = motor.sample(531 * MS, 0.5)
    law = load_config('circle', 'realizable').build('left_motor_controller')
    assert first == SpeedController(law).step(2.0, 0.5, 0.0, 0.0)[0]


def test_the_voltage_never_exceeds_the_battery(motor):
    answers = drive(motor, 0, 100, setpoint=50.0, speed=-9.0)
    assert max(abs(a) for a in answers) == 24.0


def test_e_stop_gives_exactly_zero_volts_until_a_reset_which_is_refused_while_asserted(
        motor):
    client = motor.node.create_client(Trigger, NAME + '/reset_e_stop')
    assert client.wait_for_service(timeout_sec=30)
    assert all(a != 0.0 for a in drive(motor, 0, 20))
    motor.deliver(motor.e_stop, Bool(data=True))
    motor.spin_until(lambda: motor.latched[-1:] == [True])
    assert all(a == 0.0 for a in drive(motor, 20, 30))
    status = motor.wait_status(NAME, lambda s: 'e-stop latched' in s.message)
    assert Level.of(status.level) == ERROR

    def reset():
        future = client.call_async(Trigger.Request())
        motor.spin_until(future.done, 10)
        return future.result()
    refused = reset()
    assert not refused.success and 'still asserted' in refused.message
    assert all(a == 0.0 for a in drive(motor, 50, 20))
    motor.deliver(motor.e_stop, Bool(data=False))      # released, but still latched
    assert all(a == 0.0 for a in drive(motor, 70, 20))
    accepted = reset()
    assert accepted.success
    motor.spin_until(lambda: motor.latched[-1:] == [False])
    assert all(a != 0.0 for a in drive(motor, 90, 20))
    # The robot's reset: one message on e_stop_reset resets every motor controller.
    robot_reset = motor.node.create_publisher(Empty, topics.E_STOP_RESET,
                                              profile(topics.E_STOP_RESET))
    motor.deliver(motor.e_stop, Bool(data=True))
    motor.spin_until(lambda: motor.latched[-1:] == [True])
    assert all(a == 0.0 for a in drive(motor, 110, 20))
    motor.deliver(motor.e_stop, Bool(data=False))      # the release before the reset
    motor.spin_until(lambda: robot_reset.get_subscription_count() > 0, 30)
    motor.deliver(robot_reset, Empty())
    motor.spin_until(lambda: motor.latched[-1:] == [False])
    assert all(a != 0.0 for a in drive(motor, 130, 20))


@pytest.mark.parametrize('motor', NO_WATCHDOG, indirect=True)
def test_limits_tightened_at_run_time_take_effect_and_switching_one_off_is_refused(motor):
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient
    client = AsyncParameterClient(motor.node, NAME.lstrip('/'))
    assert client.wait_for_services(timeout_sec=60.0)

    def set_(name, value):
        future = client.set_parameters([Parameter(name, value=value)])
        motor.spin_until(future.done, 30)
        return future.result().results[0]
    off = set_('setpoint_timeout', 0.0)
    assert not off.successful and 'safety limit' in off.reason
    assert set_('setpoint_timeout', 0.1).successful
    assert set_('voltage_limit', 6).successful          # an integer: taken as 6.0 V
    # As in the stale-setpoint test, but stale after 0.1 s now, and clamped to 6 V before.
    motor.setpoint(0, 3.0, wait=True)
    answers = drive(motor, 1, 200, speed=-5.0, fresh_setpoints=False)
    assert all(a is not None for a in answers)
    assert max(abs(a) for a in answers[:99]) == 6.0
    assert all(a == 0.0 for a in answers[100:])


def test_the_controller_reads_the_newest_encoder_sample_only(tmp_path):
    # A controller that falls behind (a slow, busy computer) must answer the newest sample,
    # not work through the ones the driver has replaced: keep-last-1, best effort, on its
    # joint_states subscription (keep-last-5 left the hardware emulator's circle 6 cm off its
    # path on a loaded two-core machine, docs/hardware.md). Built in this process with the
    # graph's own parameter file, so the subscription rclpy made can be read back.
    import rclpy
    from rclpy.qos import HistoryPolicy, ReliabilityPolicy

    from mower_control.nodes.motor_controller import MotorControllerNode
    from node_harness import params_file
    params = params_file(tmp_path)
    rclpy.init()
    try:
        node = MotorControllerNode(cli_args=['--ros-args', '-r', '__node:=left_motor_controller',
                                             '--params-file', str(params), '-p',
                                             'use_sim_time:=false'])
        try:
            (sub,) = [s for s in node.subscriptions if s.topic_name == '/joint_states']
            qos = sub.qos_profile
            assert (qos.history, qos.depth) == (HistoryPolicy.KEEP_LAST, 1)
            assert qos.reliability == ReliabilityPolicy.BEST_EFFORT
        finally:
            node.destroy_node()
    finally:
        rclpy.try_shutdown()
