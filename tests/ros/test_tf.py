"""/tf and /tf_static through the tf2_msgs built in ros2_ws (setup.sh): odom -> base_link with
every pose, stamped like it and equal to it; the robot's frames once, latched, for a subscriber
that joins late too; both in a bag, decoded by rosbags with the definitions the bag carries."""

import time
from pathlib import Path

import rclpy
from nav_msgs.msg import Odometry
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from tf2_msgs.msg import TFMessage

from helpers import launch, start_launch, stop
from mower_msgs_py import convert, topics

RELIABLE_DEEP = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
FRAMES = {'gnss_link', 'imu_link', 'left_wheel_link', 'right_wheel_link'}


class Listener:
    """A plain rclpy node: /tf, odom and /tf_static, and a second /tf_static reader later."""

    def __init__(self) -> None:
        rclpy.init()
        self.node = rclpy.create_node('tf_listener')
        self.tf: dict[int, tuple] = {}
        self.odom: dict[int, tuple] = {}
        self.static: list[TFMessage] = []
        self.late: list[TFMessage] = []
        self.tf_count = 0
        self.node.create_subscription(TFMessage, topics.TF, self.on_tf, RELIABLE_DEEP)
        self.node.create_subscription(Odometry, topics.ODOM, self.on_odom, RELIABLE_DEEP)
        self.node.create_subscription(TFMessage, topics.TF_STATIC, self.static.append, LATCHED)

    def on_tf(self, msg: TFMessage) -> None:
        for t in msg.transforms:
            assert (t.header.frame_id, t.child_frame_id) == ('odom', 'base_link')
            r, p = t.transform.rotation, t.transform.translation
            self.tf[convert.to_ns(t.header.stamp)] = (p.x, p.y, p.z, r.x, r.y, r.z, r.w)
        self.tf_count += 1

    def on_odom(self, msg: Odometry) -> None:
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
        assert (msg.header.frame_id, msg.child_frame_id) == ('odom', 'base_link')
        self.odom[convert.to_ns(msg.header.stamp)] = (p.x, p.y, p.z, q.x, q.y, q.z, q.w)

    def join_late(self) -> None:
        self.node.create_subscription(TFMessage, topics.TF_STATIC, self.late.append, LATCHED)

    def spin_until(self, done, timeout: float) -> None:
        deadline = time.monotonic() + timeout
        while not done():
            assert time.monotonic() < deadline, 'timed out'
            rclpy.spin_once(self.node, timeout_sec=0.02)

    def close(self) -> None:
        self.node.destroy_node()
        rclpy.try_shutdown()


def check_static(msg: TFMessage) -> None:
    frames = {t.child_frame_id: t for t in msg.transforms}
    assert set(frames) == FRAMES and {t.header.frame_id for t in msg.transforms} == {'base_link'}
    # config/profiles: track 0.3 m, the antenna 0.2 m ahead of base_link (sensing.antenna_x).
    assert frames['left_wheel_link'].transform.translation.y == 0.15
    assert frames['right_wheel_link'].transform.translation.y == -0.15
    assert frames['gnss_link'].transform.translation.x == 0.2


def test_a_subscriber_gets_every_pose_on_tf_and_the_frames_once_even_joining_late(tmp_path):
    proc, _, _ = start_launch(tmp_path, '--scenario', 'circle', '--duration', '20')
    listener = Listener()
    try:
        listener.spin_until(lambda: listener.tf_count >= 300, 120)
        listener.join_late()                  # 3 s of simulated time after the first pose
        listener.spin_until(lambda: listener.late, 30)
        listener.spin_until(lambda: min(max(listener.tf, default=0),
                                        max(listener.odom, default=0)) >= 19_990_000_000, 180)
        code = proc.wait(60)
    finally:
        stop(proc)
        listener.close()
    assert code == 0, proc.stderr.read()
    # Every pose from the first received on, 10 ms apart (100 Hz), each equal to the odom
    # pose of the same stamp, bit for bit.
    stamps = sorted(listener.tf)
    period = 10_000_000
    assert stamps == list(range(stamps[0], stamps[-1] + period, period))
    assert len(stamps) > 1500
    for ns in stamps:
        assert listener.tf[ns] == listener.odom[ns], ns
    assert len(listener.static) == 1 and len(listener.late) == 1
    check_static(listener.static[0])
    check_static(listener.late[0])


def test_a_bag_holds_tf_and_tf_static_decoded_with_its_own_definitions(tmp_path):
    from rosbags.highlevel import AnyReader
    bag = tmp_path / 'bag'
    launch(tmp_path, '--scenario', 'circle', '--duration', '3', '--record', str(bag))
    with AnyReader([Path(bag)]) as reader:        # no typestore: the bag's definitions
        conns = {c.topic: c for c in reader.connections}
        assert conns[topics.TF].msgtype == conns[topics.TF_STATIC].msgtype == \
            'tf2_msgs/msg/TFMessage'
        assert 'geometry_msgs/TransformStamped[] transforms' in conns[topics.TF].msgdef.data
        tf, odom, static = {}, {}, []
        odom_topic = '/' + topics.ODOM
        for conn, _, raw in reader.messages([conns[topics.TF], conns[topics.TF_STATIC],
                                             conns[odom_topic]]):
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic == odom_topic:
                p = msg.pose.pose.position
                odom[msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec] = (p.x, p.y)
            elif conn.topic == topics.TF:
                (t,) = msg.transforms
                tf[t.header.stamp.sec * 10**9 + t.header.stamp.nanosec] = (
                    t.transform.translation.x, t.transform.translation.y)
            else:
                static.append(msg)
    assert len(tf) == len(odom) == 300 and tf == odom
    assert len(static) == 1
    assert {t.child_frame_id for t in static[0].transforms} == FRAMES
