"""A stand-in planner for the tests: publishes nav_msgs/Path plans on ``plan`` as a real one
does (reliable, transient local), each once.

``python plan_publisher.py PLAN.yaml [AT_S PLAN2.yaml ...]``: the first plan at once, each
next one when ``/clock`` stripes ``AT_S`` seconds. Prints ``published N`` after each; runs
until SIGINT, then shuts down cleanly.
"""

import signal
import sys

import rclpy
import yaml
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from nav_msgs.msg import Path

from mower_msgs_py import convert, topics
from mower_msgs_py.nodes.qos import profile


def load(path: str) -> tuple[str, list]:
    doc = yaml.safe_load(open(path))
    return doc.get('frame_id', 'odom'), doc['poses']


class Planner(Node):
    def __init__(self, plans: list[tuple[float, str]]) -> None:
        super().__init__('test_planner')
        self.pub = self.create_publisher(Path, topics.PLAN, profile(topics.PLAN))
        self.plans = plans
        self.sent = 0
        self.create_subscription(Clock, topics.CLOCK, self.on_clock, 10)
        self.publish_next()

    def publish_next(self) -> None:
        frame, poses = load(self.plans[self.sent][1])
        self.pub.publish(convert.path_message(0, [(x, y, 0.0, 1.0) for x, y in poses], frame))
        self.sent += 1
        print(f'published {self.sent}', flush=True)

    def on_clock(self, msg: Clock) -> None:
        if self.sent < len(self.plans) and convert.to_ns(msg.clock) * 1e-9 >= \
                self.plans[self.sent][0]:
            self.publish_next()


def main() -> None:
    args = sys.argv[1:]
    plans = [(0.0, args[0])] + [(float(a), p) for a, p in zip(args[1::2], args[2::2])]
    rclpy.init()
    node = Planner(plans)
    stop = []
    signal.signal(signal.SIGINT, lambda *_: stop.append(1))
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    while not stop:
        rclpy.spin_once(node, timeout_sec=0.05)
    node.destroy_node()
    rclpy.shutdown()


if __name__ == '__main__':
    main()
