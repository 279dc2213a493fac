"""Managed (lifecycle) nodes: the standard ``~/change_state`` and ``~/get_state`` drive and show
them, an inactive motor controller publishes no voltage, deactivation gives exactly 0 V, and
the launchers bring the nodes up in order and name one that fails its configure.

The motor controller is the one driven by hand here (the control output with the blades'
risk); the kinematic controller and the pose estimator are managed by the same base
(``mower_msgs_py.nodes.managed``) and go through configure and activate in every launcher-run
test of the processes layout (``tests/ros/test_graph_equals_offline.py``: still bit for bit).
"""

import subprocess
import time

import rclpy
from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState, GetState
from sensor_msgs.msg import JointState

from helpers import OutputWatcher, launch, start_launch, stop
from mower_msgs_py import convert, topics
from mower_msgs_py.levels import Level
from mower_msgs_py.nodes.qos import profile
from node_harness import Probe, executable, params_file, start_node, stop_node, values

MS = 1_000_000
NAME = 'left_motor_controller'


class Manager:
    """The test's side of the lifecycle services of one node."""

    def __init__(self, probe: Probe, name: str) -> None:
        self.probe = probe
        node = probe.node
        self.change = node.create_client(ChangeState, f'/{name}/change_state')
        self.get = node.create_client(GetState, f'/{name}/get_state')

    def _call(self, client, request, retry: bool = True):
        """The response; asked again after 5 s (``retry``): a client can see the service
        before the service's response reaches it, and then the first response is lost."""
        assert client.wait_for_service(timeout_sec=60), 'no lifecycle service'
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            future = client.call_async(request)
            try:
                self.probe.spin_until(future.done, 5)
                return future.result()
            except AssertionError:
                client.remove_pending_request(future)
                if not retry:
                    return None
        raise AssertionError('no response in 60 s')

    def state(self) -> str:
        return self._call(self.get, GetState.Request()).current_state.label

    def transition(self, transition_id: int) -> bool:
        goal = {Transition.TRANSITION_CONFIGURE: 'inactive',
                Transition.TRANSITION_ACTIVATE: 'active',
                Transition.TRANSITION_DEACTIVATE: 'inactive',
                Transition.TRANSITION_CLEANUP: 'unconfigured',
                Transition.TRANSITION_ACTIVE_SHUTDOWN: 'finalized'}[transition_id]
        request = ChangeState.Request(transition=Transition(id=transition_id))
        for _ in range(12):
            response = self._call(self.change, request, retry=False)
            if response is not None:
                return response.success
            if self.state() == goal:          # carried out; only the response was lost
                return True
        raise AssertionError('no response to the transition in 60 s')


def samples(probe: Probe, first_ms: int, count: int, speed: float = 1.0) -> None:
    """Encoder samples, each delivered (acknowledged by every reader) before the next."""
    for k in range(first_ms, first_ms + count):
        probe.deliver(probe.joints, convert.wheel_joint_states(k * MS, (0.0, 0.0), (speed, 0.0)))


def test_a_motor_controller_goes_through_its_states_from_outside(tmp_path):
    proc, out = start_node(NAME, params_file(tmp_path, node_sets={NAME: {'autostart': False}}))
    probe = Probe()
    try:
        out.wait_for('waiting for configure', 60)
        manager = Manager(probe, NAME)
        assert manager.state() == 'unconfigured'
        status = probe.wait_status('/' + NAME, lambda s: True)
        assert values(status)['lifecycle_state'] == 'unconfigured'
        assert probe.joints.get_subscription_count() == 0          # nothing made yet

        # Configured: its readers exist, its parameters are declared; inactive it publishes
        # no voltage, whatever it is sent (a setpoint, then 30 samples).
        assert manager.transition(Transition.TRANSITION_CONFIGURE)
        assert manager.state() == 'inactive'
        probe.wait_matched(probe.joints, probe.setpoints)
        probe.setpoint(0, 3.0, wait=True)
        samples(probe, 1, 30)
        probe.spin(0.5)
        assert probe.voltages == []
        status = probe.wait_status('/' + NAME, lambda s: 'inactive' in s.message)
        assert values(status)['lifecycle_state'] == 'inactive'

        # Activated from outside: every sample is answered, the law drives the wheel.
        assert manager.transition(Transition.TRANSITION_ACTIVATE)
        assert manager.state() == 'active'
        answers = [probe.sample(k * MS, 1.0, timeout=10.0) for k in range(31, 61)]
        assert all(a is not None and a > 0.0 for a in answers), answers

        # Deactivated: exactly 0 V at once (stamped with the last sample answered), then
        # nothing, though setpoints and samples keep coming.
        assert manager.transition(Transition.TRANSITION_DEACTIVATE)
        probe.spin_until(lambda: probe.voltages[-1] == (60 * MS, 0.0), 10)
        heard = len(probe.voltages)
        probe.setpoint(70 * MS, 3.0, wait=True)
        samples(probe, 61, 30)
        probe.spin(0.5)
        assert len(probe.voltages) == heard and probe.voltages[-1][1] == 0.0
        assert manager.state() == 'inactive'

        # Cleaned up: its readers are gone; configured again it reads its parameters afresh
        # and, active, answers from a restarted law.
        assert manager.transition(Transition.TRANSITION_CLEANUP)
        assert manager.state() == 'unconfigured'
        probe.spin_until(lambda: probe.joints.get_subscription_count() == 0, 30)
        assert manager.transition(Transition.TRANSITION_CONFIGURE)
        assert manager.transition(Transition.TRANSITION_ACTIVATE)
        probe.wait_matched(probe.joints, probe.setpoints)
        probe.setpoint(100 * MS, 3.0, wait=True)
        assert probe.sample(101 * MS, 1.0, timeout=10.0) > 0.0

        # Shut down while active: 0 V at once, everything released, finalized.
        assert manager.transition(Transition.TRANSITION_ACTIVE_SHUTDOWN)
        probe.spin_until(lambda: probe.voltages[-1] == (101 * MS, 0.0), 10)
        assert manager.state() == 'finalized'
        probe.spin_until(lambda: probe.joints.get_subscription_count() == 0, 30)
    finally:
        probe.close()
        assert stop_node(proc) == 0, out.text


def test_the_lifecycle_manager_brings_nodes_up_in_order_and_names_one_that_fails(tmp_path):
    good = tmp_path / 'good'
    good.mkdir()
    proc, out = start_node(NAME, params_file(good, node_sets={NAME: {'autostart': False}}))
    manager = [executable('lifecycle_manager'), '--ros-args', '-p', "driver_topic:=''",
               '-p', f'node_names:=[{NAME}]']
    try:
        out.wait_for('waiting for configure', 60)
        done = subprocess.run(manager, capture_output=True, text=True, timeout=120)
        assert done.returncode == 0, done.stderr
        out.wait_for(f'[{NAME}]: active', 30)
    finally:
        assert stop_node(proc) == 0, out.text
    bad = tmp_path / 'bad'
    bad.mkdir()
    proc, out = start_node(NAME, params_file(bad, node_sets={
        NAME: {'autostart': False, 'acceleration_source': 'plant'}}))
    try:
        out.wait_for('waiting for configure', 60)
        done = subprocess.run(manager, capture_output=True, text=True, timeout=120)
        assert done.returncode == 2
        assert f'{NAME}: configure failed' in done.stderr, done.stderr
        out.wait_for('acceleration_source = plant needs the true wheel acceleration', 30)
    finally:
        assert stop_node(proc) == 0, out.text


def test_the_launcher_names_a_node_that_fails_its_configure_and_exits_2(tmp_path):
    _, _, proc = launch(tmp_path, '--scenario', 'circle', '--layout', 'processes',
                        '--set', f'{NAME}.acceleration_source=plant', check=False)
    assert proc.returncode == 2, proc.stderr
    assert f'node {NAME}: configure failed' in proc.stderr
    assert 'acceleration_source = plant needs the true wheel acceleration' in proc.stderr


class Wheels:
    """Watches a realtime run: the left wheel's voltage commands, the voltage the plant
    applies to it (joint_states' effort) and the kinematic controller's setpoints."""

    def __init__(self, probe: Probe) -> None:
        self.commands: list[tuple[int, float]] = probe.voltages
        self.applied: list[tuple[int, float]] = []
        self.setpoints = probe.wheel_setpoints
        probe.node.create_subscription(
            JointState, topics.JOINT_STATES,
            lambda m: self.applied.append((convert.to_ns(m.header.stamp), m.effort[0])),
            profile(topics.JOINT_STATES))


def test_deactivating_a_motor_controller_in_a_realtime_run_gives_exactly_0_v(tmp_path):
    logs = tmp_path / 'logs'
    proc, _, _ = start_launch(tmp_path, '--scenario', 'circle', '--pacing', 'realtime',
                              '--layout', 'processes', '--duration', '40', '--log-dir', str(logs))
    probe = Probe('lifecycle_operator')
    wheels = Wheels(probe)
    try:
        manager = Manager(probe, NAME)
        probe.spin_until(lambda: len(wheels.applied) > 2000 and len(wheels.commands) > 1000,
                         180)
        assert manager.state() == 'active'
        status = probe.wait_status('/' + NAME, lambda s: True)
        assert values(status)['lifecycle_state'] == 'active'
        assert any(v != 0.0 for _, v in wheels.applied[-500:])      # the wheel is driven

        assert manager.transition(Transition.TRANSITION_DEACTIVATE)
        requested = len(wheels.commands)
        probe.spin_until(lambda: any(v == 0.0 for _, v in wheels.commands[requested - 1:]), 10)
        zero_at = next(i for i in range(len(wheels.commands) - 1, -1, -1)
                       if wheels.commands[i][1] == 0.0)
        setpoints_before = len(wheels.setpoints)
        probe.spin(2.0)
        # The 0 V is the last command: nothing after it, though the kinematic controller's
        # setpoints keep coming (and reach no wheel).
        assert wheels.commands[zero_at:] == [wheels.commands[zero_at]]
        assert len(wheels.setpoints) > setpoints_before + 50
        # The plant applied the last answer, then exactly 0 V, the next command: no voltage
        # between, and 0 V from then on.
        applied = [v for _, v in wheels.applied]
        first_zero = max(i for i, v in enumerate(applied) if v != 0.0) + 1
        assert applied[first_zero - 1] in {v for _, v in wheels.commands[:zero_at]}
        assert all(v == 0.0 for v in applied[first_zero:])
        assert len(applied) - first_zero > 200                    # seconds of it
        assert manager.state() == 'inactive'
    finally:
        probe.close()
        assert stop(proc, 30) in (0, 130), proc.stderr.read()
    # The plant's clock started once the managed nodes were active (the monitor's ready is
    # held until then), so no simulated time passed with the controllers inactive.
    started = logged_at(logs / 'sim_plant.log', ']: clock started')
    for name in ('kinematic_controller', 'left_motor_controller', 'right_motor_controller'):
        assert logged_at(logs / f'{name}.log', ']: active') < started


def test_no_controller_is_activated_before_the_driver_is_up(tmp_path):
    # A robot's graph (no plant, one process per node): mower-launch configures the four
    # managed nodes, then waits for the driver's joint_states; only once the driver (the
    # hardware emulator, started late here) is up are they activated, in order.
    import node_harness
    from test_hardware import ROBOT, emulator_executable
    logs = tmp_path / 'logs'
    proc, _, _ = start_launch(tmp_path, '--no-plant', '--scenario', 'circle', '--duration', '8',
                              '--layout', 'processes', '--params', ROBOT, '--log-dir', str(logs))
    probe = Probe('lifecycle_operator')
    probe.node.destroy_publisher(probe.joints)        # the probe is no driver
    names = ['pose_estimator', 'kinematic_controller', 'left_motor_controller',
             'right_motor_controller']
    managers = {n: Manager(probe, n) for n in names}
    driver = None
    try:
        deadline = time.monotonic() + 120
        while any(m.state() != 'inactive' for m in managers.values()):
            assert time.monotonic() < deadline, {n: m.state() for n, m in managers.items()}
            probe.spin(0.2)
        probe.spin(3.0)                                       # no driver: all stay inactive
        assert {n: m.state() for n, m in managers.items()} == dict.fromkeys(names, 'inactive')
        assert probe.voltages == [] and probe.wheel_setpoints == []
        node_harness.executable('sim_plant')          # the workspace on AMENT_PREFIX_PATH
        driver = subprocess.Popen([emulator_executable()], stdout=subprocess.DEVNULL,
                                  stderr=subprocess.DEVNULL)
        while any(m.state() != 'active' for m in managers.values()):
            assert time.monotonic() < deadline + 60, {n: m.state() for n, m in managers.items()}
            probe.spin(0.2)
        probe.spin_until(lambda: len(probe.voltages) > 100, 60)    # the wheel is driven
    finally:
        probe.close()
        code = stop(proc, 30)
        if driver is not None:
            assert stop_node(driver) == 0
        assert code in (0, 130), proc.stderr.read()
    # Activated in order: the estimator, then the kinematic controller, then the wheels.
    active = [logged_at(logs / f'{n}.log', ']: active') for n in names]
    assert active == sorted(active)


def logged_at(path, text) -> float:
    """The time stamp [s] of the first line of the node log at ``path`` with ``text``."""
    line = next(line for line in path.read_text().splitlines() if text in line)
    return float(line.split('[')[2].split(']')[0])


def test_a_motor_controller_composed_with_its_peer_is_cleaned_up_and_configured_again(tmp_path):
    # Both motor controllers in one process (mower_graph, the wheel loop's host), reading
    # joint_states from outside through one shared reader. The left one, cleaned up, answers
    # nothing while the right one goes on; configured again after the process was wired, it
    # reads its samples over DDS and answers again.
    params = params_file(tmp_path)
    proc = subprocess.Popen([executable('mower_graph'), '--nodes',
                             'left_motor_controller,right_motor_controller', '--ros-args',
                             '--params-file', str(params), '-p', 'use_sim_time:=false'],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    out = OutputWatcher(proc)
    probe = Probe()
    right: list[tuple[int, float]] = []
    probe.node.create_subscription(
        JointState, topics.voltage_topic('right'),
        lambda m: right.append((convert.to_ns(m.header.stamp), m.effort[0])),
        profile(topics.voltage_topic('right')))
    try:
        out.wait_for('right wheel', 60)
        manager = Manager(probe, NAME)
        assert manager.state() == 'active'                      # it brought itself up
        probe.wait_matched(probe.joints, probe.setpoints)
        probe.setpoint(0, 3.0, wait=True)
        assert probe.sample(1 * MS, 1.0, timeout=10.0) > 0.0
        assert manager.transition(Transition.TRANSITION_DEACTIVATE)
        assert manager.transition(Transition.TRANSITION_CLEANUP)
        heard = len(probe.voltages)
        samples(probe, 2, 20)
        probe.spin_until(lambda: any(s == 21 * MS for s, _ in right), 10)    # the peer answers
        assert len(probe.voltages) == heard
        assert manager.transition(Transition.TRANSITION_CONFIGURE)
        assert manager.transition(Transition.TRANSITION_ACTIVATE)
        probe.setpoint(100 * MS, 3.0, wait=True)
        deadline = time.monotonic() + 30
        answer = None
        k = 101
        while answer is None:                      # until its new DDS reader is matched
            assert time.monotonic() < deadline, out.text
            answer = probe.sample(k * MS, 1.0, timeout=0.5)
            k += 1
        assert answer > 0.0
        probe.spin_until(lambda: any(s == (k - 1) * MS for s, _ in right), 10)
    finally:
        probe.close()
        assert stop_node(proc) == 0, out.text


def test_a_configure_that_fails_releases_what_it_made_and_can_be_tried_again():
    # In this process: a managed node whose configure makes a publisher and then fails,
    # by a refused parameter or by a fault of its own. Either way the transition fails, the
    # publisher is destroyed, the reason is logged and on /diagnostics, and the node stays
    # unconfigured; a motor controller refusing a value out of its range can be asked again
    # (its parameters are not declared twice) and refuses it again.
    from rclpy.lifecycle import TransitionCallbackReturn
    from std_msgs.msg import Bool as BoolMsg

    from mower_control.nodes.motor_controller import MotorControllerNode
    from mower_msgs_py.nodes.managed import ManagedNode

    class Broken(ManagedNode):
        fault: Exception = ValueError('broken: parameter gain = -1: must be positive')

        def configure(self):
            self.create_publisher(BoolMsg, 'made_by_configure', 1)
            raise self.fault

        def report(self):
            raise AssertionError('never asked: not configured')

    rclpy.init()
    try:
        node = Broken('broken', None, cli_args=['--ros-args', '-p', 'autostart:=false'])
        for fault in (ValueError('broken: parameter gain = -1: must be positive'),
                      KeyError('a bug')):
            node.fault = fault
            assert node.trigger_configure() == TransitionCallbackReturn.FAILURE
            assert node.state_label() == 'unconfigured'
            assert node.count_publishers('made_by_configure') == 0
            level, message, report = node._lifecycle_report()
            assert level == Level.ERROR
            assert message == f'configure failed: {node.failure}' and str(fault.args[0]) in message
            assert report['lifecycle_state'] == 'unconfigured'
        assert node.faulted                          # the KeyError: the node's own fault
        node.destroy_node()
        motor = MotorControllerNode(cli_args=[
            '--ros-args', '-r', '__node:=left_motor_controller', '-p', 'autostart:=false',
            '-p', 'voltage_limit:=-5.0'])
        for _ in range(2):
            assert motor.trigger_configure() == TransitionCallbackReturn.FAILURE
            assert 'voltage_limit' in motor.failure and not motor.faulted
        motor.destroy_node()
    finally:
        rclpy.try_shutdown()


def test_no_parameter_changes_while_unconfigured_so_a_limit_is_never_loosened_by_a_cleanup():
    # In this process: a motor controller, unconfigured, refuses a change; configured, it
    # takes a tighter voltage limit and refuses a looser one; cleaned up, it refuses the looser
    # one again (cleanup, a live change, configure would otherwise loosen it), and configured
    # again it keeps the tighter value.
    from rclpy.parameter import Parameter

    from mower_control.nodes.motor_controller import MotorControllerNode

    rclpy.init()
    try:
        motor = MotorControllerNode(cli_args=[
            '--ros-args', '-r', '__node:=left_motor_controller', '-p', 'autostart:=false'])

        def change(volts):
            (result,) = motor.set_parameters([Parameter('voltage_limit', value=volts)])
            return result
        motor.trigger_configure()
        assert change(20.0).successful
        assert not change(30.0).successful                     # a safety limit: tighten only
        motor.trigger_cleanup()
        refused = change(30.0)
        assert not refused.successful and 'unconfigured' in refused.reason
        motor.trigger_configure()
        assert motor.params.current['law'].voltage_limit == 20.0
        motor.destroy_node()
    finally:
        rclpy.try_shutdown()


def test_a_deactivated_kinematic_controller_sends_zero_setpoints_once_then_none(tmp_path):
    from mower_control.geometry import quaternion_from_yaw

    def pose(stamp, x, v=0.0):
        return convert.odometry(stamp, x, 0.0, *quaternion_from_yaw(0.0), v)
    name = 'kinematic_controller'
    proc, out = start_node(name, params_file(tmp_path, node_sets={
        name: {'autostart': False, 'odom_timeout': 0.0}}))
    probe = Probe()
    try:
        out.wait_for('waiting for configure', 60)
        manager = Manager(probe, name)
        assert manager.transition(Transition.TRANSITION_CONFIGURE)
        assert manager.transition(Transition.TRANSITION_ACTIVATE)
        probe.wait_matched(probe.odom, probe.reference)
        probe.deliver(probe.reference, pose(0, 1.0, 0.1))       # the robot 1 m behind
        probe.deliver(probe.odom, pose(0, 0.0))
        probe.spin_until(lambda: any(s[0] == 0 for s in probe.wheel_setpoints), 10)
        assert probe.wheel_setpoints[-1][1:] != (0.0, 0.0)      # it drives
        assert manager.transition(Transition.TRANSITION_DEACTIVATE)
        probe.spin_until(lambda: probe.wheel_setpoints[-1] == (0, 0.0, 0.0), 10)
        heard = len(probe.wheel_setpoints)
        for k in range(1, 6):                                  # poses keep coming
            probe.reference.publish(pose(k * MS * 10, 1.0, 0.1))
            probe.odom.publish(pose(k * MS * 10, 0.0))
            probe.spin(0.1)
        probe.spin(0.5)
        assert len(probe.wheel_setpoints) == heard             # answered by nothing
    finally:
        probe.close()
        assert stop_node(proc) == 0, out.text


def test_a_lost_transition_response_is_made_up_for_by_the_state_not_asked_twice():
    # A service can be ready to a client before its response path is matched, and then that
    # response never comes (CI lost one). A node here that carries out its configure at once
    # but answers only after the manager has given up on the answer (RETRY_S): the manager
    # reads ~/get_state, finds the node inactive, and goes on; the node is asked once. Asked
    # again, a node would be configured twice (a refused transition, a failed bring-up).
    from rclpy.callback_groups import ReentrantCallbackGroup
    from rclpy.executors import MultiThreadedExecutor
    from lifecycle_msgs.msg import State
    import threading
    from mower_control.nodes import lifecycle_manager as lm
    probe = Probe()
    server = rclpy.create_node('slow_to_answer')
    state = {'label': 'unconfigured', 'asked': 0}
    answered = threading.Event()

    def change(request, response):
        state['asked'] += 1
        state['label'] = 'inactive'
        time.sleep(lm.RETRY_S + 1.5)            # the answer comes too late to be waited for
        response.success = True
        answered.set()
        return response

    def get(request, response):
        response.current_state = State(label=state['label'])
        return response
    group = ReentrantCallbackGroup()
    server.create_service(ChangeState, '/slow_to_answer/change_state', change,
                          callback_group=group)
    server.create_service(GetState, '/slow_to_answer/get_state', get, callback_group=group)
    executor = MultiThreadedExecutor(num_threads=3)
    executor.add_node(server)
    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()
    try:
        started = time.monotonic()
        lm.change_state(probe.node, ['/slow_to_answer'], 'configure',
                        lambda: rclpy.spin_once(probe.node, timeout_sec=0.05), timeout=60.0)
        assert state == {'label': 'inactive', 'asked': 1}
        assert time.monotonic() - started < lm.RETRY_S + 20.0
    finally:
        answered.wait(lm.RETRY_S + 5.0)           # its late answer sent before it goes
        executor.shutdown()
        thread.join(10)
        server.destroy_node()
        probe.close()
