"""The launcher's monitor: a node that watches the graph on its topics and records the bag.

It keeps the motor controllers' states and the tracking error in ``TraceSet`` (numeric
arrays, ``mower_sim.records.traces``), the newest ``/diagnostics`` status of every node, and with a
``BagWriter`` every topic of the suite as received.

In lockstep it is part of the plant's barrier (``mower_sim.plant.lockstep``): it reports on
``observed`` the newest stamp up to which it holds every sample, and the plant runs at most 50
steps ahead of it, so the monitor holds the run from step 0 whatever the machine's speed. In
realtime it reports once that its subscriptions are matched and the control path is wired (every
node's reader of a control input matched to the topic's writers, as each node says on
``inputs_matched``, and the managed nodes active); the plant starts its clock on that, and
nothing waits for the monitor afterwards; what it missed is counted by the launcher (the
controllers' ``sequence`` channel).
"""

from __future__ import annotations

import functools
import struct
import time
from typing import TYPE_CHECKING, Any, Callable

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.clock import Clock, ClockType
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.serialization import deserialize_message
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Header

from mower_control.geometry import yaw_from_quaternion
from mower_msgs_py import convert, topics
from mower_msgs_py.levels import Level
from mower_msgs_py.nodes import inputs_matched
from mower_msgs_py.nodes.qos import profile
from mower_sim.records.traces import SampleCounter, TraceSet

if TYPE_CHECKING:
    from mower_sim.records.bag import BagWriter

ACK_PERIOD_S = 0.1        # wall time between repeats of an unchanged progress report
READY = 0                 # the realtime report: matched (no sample is held before time 0)
MONITOR_NAME = 'mower_launch_monitor'


class Monitor:
    """Subscriptions of the launcher's monitor node ``node`` (in the robot's namespace)."""

    def __init__(self, node: Node, bag: BagWriter | None = None, namespace: str = '',
                 ack_every_ns: int = 0) -> None:
        """``ack_every_ns`` > 0 (lockstep): report progress on ``observed`` each time the
        monitor holds that much more of the run."""
        self.traces = TraceSet()
        self.mission_complete = False
        self.first: tuple[float, int] | None = None      # (wall time, stamp) of samples
        self.last: tuple[float, int] = (0.0, 0)
        self.node = node
        self.bag = bag
        self.matched: dict[str, int] = {}
        self.status: dict[str, tuple[int, str, dict[str, str]]] = {}   # newest per node
        self.worst: dict[str, tuple[int, str]] = {}                    # worst level per node
        self._names: dict[str, str] = {}                  # topic -> name in the bag
        self.wired_nodes: frozenset[str] = frozenset()    # whose control inputs are waited for
        # Realtime: "ready" is held back while the launcher brings managed nodes up, so the
        # plant's clock starts once the controllers are active, not while they are inactive.
        self.hold_ready = False
        self.inputs: dict[str, dict[str, int]] = {}       # node -> {topic: writers matched}
        node.create_subscription(DiagnosticStatus, topics.INPUTS_MATCHED, self._inputs,
                                 profile(topics.LATCHED._replace(depth=100)))
        if bag is not None:
            self._record_the_rest(namespace)
        for wheel in topics.WHEELS:
            name = topics.controller_state_topic(wheel)
            self._subscribe(JointState, name, functools.partial(self._motor, wheel))
        self._subscribe(JointState, topics.TRACKING_ERROR, self._tracking)
        # The true pose, where the plant or the emulator publishes one (never matched on a
        # robot: not waited for).
        self._subscribe(Odometry, topics.GROUND_TRUTH, self._truth, waited=False)
        self._subscribe(Bool, topics.MISSION_COMPLETE, self._done)
        # Realtime: the encoder samples themselves, counted (never stored), so that a sample
        # no controller answered is counted too. Lockstep answers every one by construction.
        self.encoder = SampleCounter()
        if not ack_every_ns:      # taken serialised: only the stamp is read (_encoder)
            node.create_subscription(JointState, topics.JOINT_STATES, self._encoder,
                                     profile(topics.SENSOR._replace(depth=1000)), raw=True)
        if bag is None:          # else recorded (and read) by _record_the_rest
            node.create_subscription(DiagnosticArray, '/diagnostics', self._diagnostics,
                                     profile(topics.MONITOR))
        self._ack_every = ack_every_ns
        self._acked: int | None = None
        self._sink: Callable[[dict[str, np.ndarray]], None] | None = None
        self._stream_every = 0
        self._streamed: int | None = None       # the newest stamp handed to the sink
        self._relative = False
        self.streamed = {'motor': 0, 'tracking': 0}
        self.held_max = 0                       # the most trace rows held at once
        self.live: Any = None                   # mower-launch --live (attach_live)
        # Discovered by the plant before it starts (realtime too, where nothing is sent).
        self._pub_ack = node.create_publisher(Header, topics.OBSERVED,
                                              profile(topics.OBSERVED))
        node.create_timer(ACK_PERIOD_S, self._repeat_ack,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))

    # -- recording ------------------------------------------------------------------------
    def _bag_name(self, topic: str) -> str:
        """The topic's resolved name (computed once: the node may be gone at the end)."""
        if topic not in self._names:
            self._names[topic] = self.node.resolve_topic_name(topic)
        return self._names[topic]

    def _record_the_rest(self, namespace: str) -> None:
        from mower_sim.records.bag import RUN_TOPIC, bag_qos
        bag = self._recorder()
        t = topics
        typed = (t.TRACKING_ERROR, t.MISSION_COMPLETE, t.GROUND_TRUTH) + tuple(
            t.controller_state_topic(w) for w in t.WHEELS)
        for topic, type_name in t.MESSAGE_TYPES.items():
            qos = t.QOS[topic]
            name = topic
            if topic == t.CLOCK and namespace:
                name = '/' + namespace.strip('/') + '/clock'     # remapped with the robot
            bag.add_topic(self._bag_name(name), type_name, bag_qos(
                qos.reliable, qos.transient_local, qos.keep_all, qos.depth))
            if topic in typed:
                continue                                 # recorded by the typed callbacks
            callback = (self._raw_diagnostics if topic == '/diagnostics' else
                        lambda data, n=self._bag_name(name): self._raw(n, data))
            self.node.create_subscription(
                t.message_class(type_name), name, callback, self._reader_qos(qos), raw=True)
        bag.add_topic(self._bag_name(RUN_TOPIC), 'std_msgs/msg/String',
                      bag_qos(True, True, False, 1))

    @staticmethod
    def _reader_qos(qos: topics.QosSpec) -> QoSProfile:
        """A reader that matches the writer and keeps everything it is sent."""
        return profile(qos._replace(keep_all=True, depth=1000))

    def _recorder(self) -> BagWriter:
        """The bag (only called when recording)."""
        assert self.bag is not None
        return self.bag

    def write_run_info(self, info: dict) -> None:
        from mower_sim.records.bag import RUN_TOPIC
        self._recorder().write_run_info(self._bag_name(RUN_TOPIC), time.time_ns(), info)

    def _raw(self, name: str, data: bytes) -> None:
        self._recorder().write(name, time.time_ns(), data)

    def _raw_diagnostics(self, data: bytes) -> None:
        self._raw(self._bag_name('/diagnostics'), data)
        self._diagnostics(deserialize_message(data, DiagnosticArray))

    def _subscribe(self, kind: type, topic: str, callback: Callable[[Any], None],
                   waited: bool = True) -> None:
        """A monitored topic; when recording, received serialised and written as received
        (rclpy's serialize_message pads its buffer with stray bytes, so nothing is
        re-serialised here). ``waited``: its publisher must be matched before the run."""
        if waited:
            self.matched[topic] = 0

        def on_matched(info: Any, topic: str = topic) -> None:
            if waited:
                self.matched[topic] = info.current_count
        events = SubscriptionEventCallbacks(matched=on_matched)
        qos = profile(topics.MONITOR if topic in topics.OBSERVER_TOPICS else topic)
        if self.bag is None:
            self.node.create_subscription(kind, topic, callback, qos, event_callbacks=events)
            return
        name = self._bag_name(topic)
        bag = self.bag

        def on_raw(data: bytes, kind: type = kind, name: str = name) -> None:
            bag.write(name, time.time_ns(), data)
            callback(deserialize_message(data, kind))
        self.node.create_subscription(kind, topic, on_raw, qos, event_callbacks=events,
                                      raw=True)

    def all_matched(self) -> bool:
        """True once every recorded topic has a matched publisher (nothing will be lost)."""
        return all(count > 0 for count in self.matched.values())

    # -- the control path's wiring (realtime start) -------------------------------------------
    def _inputs(self, msg: DiagnosticStatus) -> None:
        name, counts = inputs_matched.read(msg)
        self.inputs[name] = counts

    def unwired(self) -> list[str]:
        """``node: topic`` of each control input of ``wired_nodes`` not yet matched: a node
        not in the graph yet, a reader its node reports unmatched on a topic that has a writer,
        or a reader the graph shows whose node has not reported yet. Empty: every sample the
        control path sends is received. The reports decide where they are in (the graph may
        not know yet which node an endpoint belongs to)."""
        graph = self.node
        namespace = graph.get_namespace()
        here = {name for name, ns in graph.get_node_names_and_namespaces() if ns == namespace}
        missing = [f'{name}: not discovered' for name in sorted(self.wired_nodes - here)]
        for name in sorted(self.wired_nodes & set(self.inputs)):
            for resolved, writers in sorted(self.inputs[name].items()):
                if writers == 0 and graph.get_publishers_info_by_topic(resolved):
                    missing.append(f'{name}: {resolved}')
        for topic in topics.CONTROL_INPUTS:
            resolved = graph.resolve_topic_name(topic)
            if not graph.get_publishers_info_by_topic(resolved):
                continue                     # nothing to match yet (the plant not started)
            for reader in graph.get_subscriptions_info_by_topic(resolved):
                name = reader.node_name
                if reader.node_namespace == namespace and name in self.wired_nodes and \
                        name not in self.inputs:
                    missing.append(f'{name}: {resolved} (not reported)')
        return missing

    # -- streaming (mower-launch --stream) ---------------------------------------------------
    def stream(self, sink: Callable[[dict[str, np.ndarray]], None], every_ns: int,
               relative: bool = False) -> None:
        """Hand the traces to ``sink`` in chunks of ``every_ns`` of stamps, as they are
        complete (both wheels and the tracking error in), keeping only the rest: the monitor
        then holds a chunk, not the mission. ``relative``: times from the first sample."""
        self._sink, self._stream_every, self._relative = sink, every_ns, relative

    def _stream_chunk(self, until: int) -> None:
        assert self._sink is not None
        origin = self.first[1] if self._relative and self.first is not None else 0
        self.held_max = max(self.held_max, self.traces.rows_held())
        chunk = self.traces.take_until(until, origin)
        self.streamed['motor'] += len(chunk['t'])
        self.streamed['tracking'] += len(chunk['t_kin'])
        self._streamed = until
        self._sink(chunk)

    def _maybe_stream(self) -> None:
        until = self.traces.complete_until()
        if until is not None and (self._streamed is None or
                                  until >= self._streamed + self._stream_every):
            self._stream_chunk(until)

    def finish_stream(self) -> None:
        """The end of the run: everything still held goes to the sink."""
        if self._sink is not None:
            self._stream_chunk(2 ** 62)

    # -- the live view (mower-launch --live) ---------------------------------------------
    def attach_live(self, view: Any) -> None:
        """Hand every sample to ``view`` too (``mower_sim.graph.live_view.LiveView``: O(1)
        per sample, never waiting), and the lawn and plan (latched topics) as they come."""
        from nav_msgs.msg import Path
        from visualization_msgs.msg import MarkerArray
        self.live = view
        self.node.create_subscription(
            Path, topics.MOW_PATH, lambda m: view.set_plan(convert.path_points(m)[1]),
            profile(topics.QOS[topics.MOW_PATH]))
        self.node.create_subscription(
            MarkerArray, topics.LAWN_MARKERS,
            lambda m: view.set_strips(convert.marker_strips(m)),
            profile(topics.QOS[topics.LAWN_MARKERS]))

    # -- samples --------------------------------------------------------------------------
    def _encoder(self, data: bytes) -> None:
        """A serialised JointState: its header stamp is the first field after the 4-byte CDR
        encapsulation (sec int32, nanosec uint32, in the byte order the encapsulation names),
        read without deserialising the message."""
        order = '<' if data[1] & 1 else '>'
        sec, nanosec = struct.unpack_from(order + 'iI', data, 4)
        self.encoder.add(sec * 1_000_000_000 + nanosec)

    def _motor(self, wheel: str, msg: JointState) -> None:
        stamp = convert.to_ns(msg.header.stamp)
        self.traces.add_motor(wheel, stamp, msg.position)
        if self.live is not None:
            self.live.motor(wheel, stamp, msg.position)
        if wheel == 'left':
            now = time.monotonic()
            if self.first is None:
                self.first = (now, stamp)
                self.encoder.open(stamp)
            self.last = (now, stamp)
        elif self._ack_every:
            self._ack()
        if self._sink is not None:
            self._maybe_stream()

    def _tracking(self, msg: JointState) -> None:
        self.traces.add_tracking(convert.to_ns(msg.header.stamp), msg.position)
        if self.live is not None:
            self.live.tracking(convert.to_ns(msg.header.stamp), msg.position)
        if self._ack_every:
            self._ack()
        if self._sink is not None:
            self._maybe_stream()

    def _truth(self, msg: Odometry) -> None:
        stamp, x, y, q, _, _ = convert.pose_of(msg)
        yaw = yaw_from_quaternion(*q)
        self.traces.add_truth(stamp, x, y, yaw)
        if self.live is not None:
            self.live.truth(stamp, x, y, yaw)

    def _done(self, msg: Bool) -> None:
        self.mission_complete = self.mission_complete or msg.data

    def _diagnostics(self, msg: DiagnosticArray) -> None:
        for status in msg.status:
            level = int(Level.of(status.level))
            self.status[status.name] = (level, status.message,
                                        {kv.key: kv.value for kv in status.values})
            if level > self.worst.get(status.name, (-1, ''))[0]:
                self.worst[status.name] = (level, status.message)
            if self.live is not None:
                self.live.status(status.name, level, status.message)

    # -- progress (lockstep) --------------------------------------------------------------
    def _ack(self) -> None:
        until = self.traces.complete_until()
        if until is not None and (self._acked is None or until >= self._acked + self._ack_every):
            self._send_ack(until)

    def _repeat_ack(self) -> None:
        if self._acked is not None:
            self._send_ack(self._acked)      # a report lost before matching is sent again
        elif not self._ack_every and not self.hold_ready and self.all_matched() and \
                not self.unwired():
            # Realtime: "ready", once every monitored topic has a matched writer and the
            # control path is wired; the plant starts its clock on it (and does not wait for
            # the monitor afterwards).
            self._send_ack(READY)

    def _send_ack(self, until: int) -> None:
        self._acked = until
        msg = Header(frame_id=MONITOR_NAME)
        msg.stamp = convert.to_stamp(until)
        self._pub_ack.publish(msg)

    # -- the run's figures ----------------------------------------------------------------
    def stepping_rate(self) -> float:
        """Simulated seconds per wall second from the first to the last sample."""
        if self.first is None or self.last[0] <= self.first[0]:
            return 0.0
        return (self.last[1] - self.first[1]) * 1e-9 / (self.last[0] - self.first[0])

    def latest_time(self) -> float:
        return self.traces.latest_time()

    def states_lost(self, from_first: bool = False) -> int:
        return self.traces.states_lost(from_first)

    def encoder_samples(self) -> int:
        """The encoder samples published from the first to the last answered one."""
        return self.encoder.within(self.last[1])

    def arrays(self, relative: bool = False, release: bool = False) -> dict[str, np.ndarray]:
        return self.traces.arrays(relative, release)
