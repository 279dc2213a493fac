"""A realtime run starts once the control path is wired, not once the launcher sees the nodes.

DDS matches a reader to a writer in the reader's own process: the launcher's monitor can see
every node while a motor controller has not yet matched the kinematic controller's setpoints
(measured once: the wheels heard their first setpoint 0.47 s into a realtime run, the robot
stood while its reference ran on, and the run left the offline run's band by 0.19 m). Each node
reports its control-input readers on ``inputs_matched``; the monitor says "ready" (on
``observed``, where the plant starts its clock) only once each is matched.

The test starts a real ``left_motor_controller`` and hosts the launcher's ``Monitor`` in its
own node. A setpoint writer whose QoS the controller's reliable reader refuses (best effort)
is one the reader never matches: the monitor must name it and stay not ready. A reliable
writer then matches, and the monitor says ready.
"""

import time

import rclpy
from rclpy.event_handler import PublisherEventCallbacks
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Header

from mower_msgs_py import topics
from mower_msgs_py.nodes.qos import profile
from mower_sim.nodes.monitor import MONITOR_NAME, READY, Monitor

from node_harness import params_file, start_node, stop_node

NAME = 'left_motor_controller'
SETPOINTS = '/' + topics.WHEEL_SETPOINTS


def test_the_monitor_is_ready_only_once_each_control_input_is_matched(tmp_path):
    proc, out = start_node(NAME, params_file(tmp_path))
    rclpy.init()
    node = rclpy.create_node(MONITOR_NAME)
    try:
        out.wait_for('left wheel', 60)
        monitor = Monitor(node)
        monitor.wired_nodes = frozenset({NAME})
        readies: list[int] = []
        node.create_subscription(Header, topics.OBSERVED,
                                 lambda m: readies.append(m.stamp.nanosec), 10)
        # What the monitor waits for besides the wiring: a writer of each topic it records.
        stand_ins = [node.create_publisher(kind, topic, profile(topic)) for kind, topic in (
            (JointState, topics.controller_state_topic('right')),
            (JointState, topics.TRACKING_ERROR), (Bool, topics.MISSION_COMPLETE))]
        refused: list[object] = []
        node.create_publisher(
            JointState, topics.WHEEL_SETPOINTS, profile(topics.SENSOR),
            event_callbacks=PublisherEventCallbacks(incompatible_qos=refused.append))

        def spin_until(condition, timeout: float = 60.0) -> None:
            deadline = time.monotonic() + timeout
            while not condition():
                assert time.monotonic() < deadline, (monitor.unwired(), monitor.inputs)
                rclpy.spin_once(node, timeout_sec=0.02)

        # The controller's reader discovered the best-effort writer and refused it; its
        # report says so, and the monitor's own topics are all matched.
        spin_until(lambda: refused and monitor.inputs.get(NAME, {}).get(SETPOINTS) == 0
                   and monitor.all_matched())
        assert f'{NAME}: {SETPOINTS}' in monitor.unwired()
        end = time.monotonic() + 1.0     # ten of the monitor's 0.1 s repeats: never ready
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.02)
        assert readies == [], 'ready while a setpoint reader was unmatched'
        node.create_publisher(JointState, topics.WHEEL_SETPOINTS,
                              profile(topics.WHEEL_SETPOINTS))
        spin_until(lambda: bool(readies))
        assert readies[0] == READY and monitor.unwired() == []
        assert monitor.inputs[NAME][SETPOINTS] == 1     # the reliable one; never the other
        del stand_ins
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        assert stop_node(proc) == 0, out.text
