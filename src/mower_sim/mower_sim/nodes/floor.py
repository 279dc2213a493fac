"""The floor of the wheel loop: its processes and messages with no control work and no observers.

    python -m mower_sim.nodes.floor plant --steps 20000
    python -m mower_sim.nodes.floor echo --wheel left     (and --wheel right)

``plant`` publishes an encoder sample (``joint_states``, the plant's message and QoS), waits
for the voltage of each wheel stamped like it (``<wheel>_wheel/voltage``) and publishes the
next; ``echo`` answers each sample with 0 V at once. Three processes, the same executor, QoS,
message construction and lockstep protocol as the graph (re-sent on loss), so the steps per
second it reaches are what the graph's lockstep loop could reach at best on this machine
(``mower-sim bench-graph`` reports each layout as a fraction of it).
"""

from __future__ import annotations

import argparse
import functools
import sys
import time

from rclpy.node import Node
from rclpy.qos import QoSProfile
from sensor_msgs.msg import JointState

from mower_msgs_py import convert, topics
from mower_msgs_py.nodes.node_main import STOP, spin_node

PERIOD_NS = 1_000_000
RESEND_S = 0.5


class FloorEcho(Node):
    """A motor controller with no law: answers every encoder sample with 0 V."""

    def __init__(self, wheel: str) -> None:
        super().__init__(f'floor_{wheel}')
        self.wheel = wheel
        self.pub = self.create_publisher(JointState, topics.voltage_topic(wheel),
                                         _qos(topics.voltage_topic(wheel)))
        self.create_subscription(JointState, topics.JOINT_STATES, self.on_sample,
                                 _qos(topics.JOINT_STATES))

    def on_sample(self, msg: JointState) -> None:
        stamp = convert.to_ns(msg.header.stamp)
        self.pub.publish(convert.voltage_command(stamp, self.wheel, 0.0))


class FloorPlant(Node):
    """A plant with no physics: step k + 1 once both voltages stamped t_k are in."""

    def __init__(self, steps: int, warmup: int) -> None:
        super().__init__('floor_plant')
        self.steps, self.warmup = steps, warmup
        self.pub = self.create_publisher(JointState, topics.JOINT_STATES,
                                         _qos(topics.JOINT_STATES))
        self.answers: dict[str, int] = {w: -1 for w in topics.WHEELS}
        for wheel in topics.WHEELS:
            self.create_subscription(JointState, topics.voltage_topic(wheel),
                                     functools.partial(self.on_voltage, wheel),
                                     _qos(topics.voltage_topic(wheel)))
        self.k = 0
        self.started = False
        self.t0 = 0.0
        self.last = time.monotonic()
        self.create_timer(0.02, self.supervise)

    def publish_step(self) -> None:
        self.pub.publish(convert.wheel_joint_states(self.k * PERIOD_NS, (0.0, 0.0), (0.0, 0.0)))

    def on_voltage(self, wheel: str, msg: JointState) -> None:
        self.answers[wheel] = max(self.answers[wheel], convert.to_ns(msg.header.stamp))
        t = self.k * PERIOD_NS
        if all(a >= t for a in self.answers.values()):
            self.k += 1
            self.last = time.monotonic()
            if self.k == self.warmup:
                self.t0 = self.last
            if self.k == self.warmup + self.steps:
                rate = self.steps / (self.last - self.t0)
                print(f'floor: {self.steps} steps in {self.last - self.t0:.3f} s: '
                      f'{rate:.0f} steps/s', flush=True)
                STOP.set()                      # ends the spin loop; the node is destroyed
                return
            self.publish_step()

    def supervise(self) -> None:
        if not self.started:
            if self.pub.get_subscription_count() >= 2 and all(
                    self.count_publishers(topics.voltage_topic(w)) for w in topics.WHEELS):
                self.started = True
                self.publish_step()
        elif time.monotonic() - self.last > RESEND_S:
            self.last = time.monotonic()
            self.publish_step()                 # lost before matching: send it again


def _qos(topic: str) -> QoSProfile:
    from mower_msgs_py.nodes.qos import profile
    return profile(topic)


def main(args: list[str] | None = None) -> int:
    argv = sys.argv[1:] if args is None else args
    p = argparse.ArgumentParser(prog='floor', description=__doc__.split('\n\n')[0])
    p.add_argument('role', choices=('plant', 'echo'))
    p.add_argument('--wheel', choices=topics.WHEELS, default='left')
    p.add_argument('--steps', type=int, default=20_000)
    p.add_argument('--warmup', type=int, default=1000)
    a, ros_args = p.parse_known_args(argv)
    if a.role == 'echo':
        return spin_node(lambda: FloorEcho(a.wheel), ros_args)
    return spin_node(lambda: FloorPlant(a.steps, a.warmup), ros_args)


if __name__ == '__main__':
    raise SystemExit(main())
