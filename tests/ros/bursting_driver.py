"""A driver that publishes half as many encoder samples again as its controllers can use.

The hardware emulator, but after every other sample a second one follows at once, stamped
half a period later: 1.5 kHz of ``joint_states`` in pairs that a controller reading keep-last-1
mostly takes as one. A run against it must count the samples no controller answered.
"""

from mower_sim.nodes.hardware_emulator import HardwareEmulatorNode

HALF_PERIOD_NS = 500_000


class Bursting:
    """A publisher that sends every other message twice, the second half a period later."""

    def __init__(self, publisher) -> None:
        self.publisher = publisher
        self.k = 0

    def publish(self, msg) -> None:
        self.publisher.publish(msg)
        self.k += 1
        if self.k % 2 == 0:
            nanosec = msg.header.stamp.nanosec + HALF_PERIOD_NS
            msg.header.stamp.sec += nanosec // 1_000_000_000
            msg.header.stamp.nanosec = nanosec % 1_000_000_000
            self.publisher.publish(msg)


class BurstingDriver(HardwareEmulatorNode):
    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.pub_joints = Bursting(self.pub_joints)


if __name__ == '__main__':
    from mower_msgs_py.nodes.node_main import spin_node
    raise SystemExit(spin_node(BurstingDriver, None))
