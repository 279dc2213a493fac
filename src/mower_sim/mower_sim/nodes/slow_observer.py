"""A slow observer: subscribes to observer topics and sleeps in every callback.

    python -m mower_sim.nodes.slow_observer --qos keep_all --sleep 0.05 \\
        left_wheel/controller_state tracking_error joint_states

What a plotter or ``ros2 bag record`` on a loaded machine looks like to the graph: a reader
that takes ``--sleep`` seconds per message. ``--qos keep_last`` asks for reliable keep-last 10,
``keep_all`` for reliable keep-all (what a recorder may ask for); ``joint_states`` is read best
effort, as its writer offers. Used by the tests and ``mower-sim bench-graph`` to show that no
observer slows or stops the control path. Prints the messages it got at the end.
"""

from __future__ import annotations

import argparse
import functools
import sys
import time

from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from mower_msgs_py import topics
from mower_msgs_py.nodes.node_main import spin_node


class SlowObserver(Node):
    def __init__(self, names: list[str], keep_all: bool, sleep: float) -> None:
        super().__init__('slow_observer')
        self.sleep = sleep
        self.received = {n: 0 for n in names}
        for name in names:
            reliable = topics.QOS.get(name, topics.RELIABLE).reliable
            qos = QoSProfile(
                depth=10, history=HistoryPolicy.KEEP_ALL if keep_all else HistoryPolicy.KEEP_LAST,
                reliability=ReliabilityPolicy.RELIABLE if reliable else
                ReliabilityPolicy.BEST_EFFORT)
            self.create_subscription(JointState, name, functools.partial(self.on_message, name),
                                     qos)
        self.get_logger().info(f'slow observer of {", ".join(names)}: '
                               f'{"keep all" if keep_all else "keep last 10"}, '
                               f'{sleep * 1e3:.0f} ms per message')

    def on_message(self, name: str, _msg: JointState) -> None:
        self.received[name] += 1
        time.sleep(self.sleep)

    def destroy_node(self) -> None:
        self.get_logger().info(f'received {self.received}')
        return super().destroy_node()


def main(args: list[str] | None = None) -> int:
    argv = sys.argv[1:] if args is None else args
    p = argparse.ArgumentParser(prog='slow_observer', description=__doc__.split('\n\n')[0])
    p.add_argument('topics', nargs='+', help='JointState topics to read')
    p.add_argument('--qos', choices=('keep_last', 'keep_all'), default='keep_last')
    p.add_argument('--sleep', type=float, default=0.05, help='seconds per message')
    a, ros_args = p.parse_known_args(argv)
    return spin_node(lambda: SlowObserver(a.topics, a.qos == 'keep_all', a.sleep), ros_args)


if __name__ == '__main__':
    raise SystemExit(main())
