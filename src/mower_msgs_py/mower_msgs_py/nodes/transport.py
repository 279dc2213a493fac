"""How a node's messages travel: through DDS (one process per node) or, for nodes composed
into one process, delivered directly between them.

``RosTransport`` is plain rclpy. ``IntraProcessTransport`` is what ``--compose`` uses: a
message published by one node of the process is handed to the subscribers of the same
(resolved) topic in the process through a queue, without serialisation, and goes out over DDS
only if a subscriber outside the process is matched. A subscription is made on DDS only for
topics that no node of the process publishes. Message order per topic is kept; the queue is
drained by ``spin_composed``, between which the executor serves timers and services.

Both transports give every DDS reader of a control input (``topics.CONTROL_INPUTS``) the
event callbacks of its node's ``inputs_matched`` report (``mower_msgs_py.nodes.inputs_matched``),
so the launcher can tell when the control path is wired.

Both transports hold the process's ``Outbox`` (``mower_msgs_py.outbox``): ``observer`` gives a
publisher for an observer topic whose ``offer`` only queues the values; the spin loop builds
and publishes them when no input is waiting.
"""

from __future__ import annotations

import threading
import time
from collections import defaultdict, deque
from typing import Any, Callable

from rclpy.executors import Executor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile

from mower_msgs_py import topics
from mower_msgs_py.nodes.inputs_matched import InputsMatched
from mower_msgs_py.nodes.qos import profile
from mower_msgs_py.nodes.node_main import running
from mower_msgs_py.outbox import BATCH, Outbox


def _qos(topic: str, qos: QoSProfile | int | None) -> QoSProfile | int:
    """The QoS given, else the suite's QoS of that topic (``topics.QOS``)."""
    return profile(topic) if qos is None else qos


class ObserverPublisher:
    """A publisher of an observer topic: ``offer(build, *args)`` queues, never publishes."""

    def __init__(self, outbox: Outbox, publisher: Any, owner: str = '') -> None:
        self._outbox = outbox
        self._publisher = publisher
        self._owner = owner

    def offer(self, build: Callable[..., Any], *args: Any) -> None:
        self._outbox.offer(self._publisher.publish, build, *args, owner=self._owner)


class _Observers:
    """The outbox of a transport and the observer publishers that feed it."""

    def __init__(self) -> None:
        self.outbox = Outbox()
        self._reports: dict[Node, InputsMatched] = {}     # one per node that reads DDS

    def _reader(self, node: Node, kind: type, topic: str, callback: Callable[[Any], None],
                qos: QoSProfile | int, **kwargs: Any) -> Any:
        """A DDS subscription; a reader of a control input is reported (``inputs_matched``)."""
        if topic in topics.CONTROL_INPUTS and 'event_callbacks' not in kwargs:
            report = self._reports.get(node)
            if report is None:
                report = self._reports[node] = InputsMatched(node)
            kwargs['event_callbacks'] = report.events(topic)
        return node.create_subscription(kind, topic, callback, qos, **kwargs)

    def observer(self, node: Node, kind: type, topic: str,
                 qos: QoSProfile | int | None = None) -> ObserverPublisher:
        return ObserverPublisher(self.outbox, self.publisher(node, kind, topic, qos),
                                 node.get_fully_qualified_name())

    def publisher(self, node: Node, kind: type, topic: str,
                  qos: QoSProfile | int | None = None) -> Any:
        raise NotImplementedError

    def forget(self, node: Node) -> None:
        """A managed node's cleanup: what the transport holds for ``node`` is let go (the
        node destroys the DDS endpoints it made itself)."""
        self._reports.pop(node, None)


class RosTransport(_Observers):
    """Publishers and subscriptions straight from rclpy."""

    def publisher(self, node: Node, kind: type, topic: str,
                  qos: QoSProfile | int | None = None) -> Any:
        return node.create_publisher(kind, topic, _qos(topic, qos))

    def subscribe(self, node: Node, kind: type, topic: str, callback: Callable[[Any], None],
                  qos: QoSProfile | int | None = None, **kwargs: Any) -> Any:
        return self._reader(node, kind, topic, callback, _qos(topic, qos), **kwargs)


# How often a composed publisher asks DDS whether a subscriber outside the process is
# matched (the question costs microseconds, a new subscriber matches in milliseconds).
OUTSIDE_REFRESH_S = 0.05


class _LocalPublisher:
    def __init__(self, transport: 'IntraProcessTransport', name: str, publisher: Any,
                 latched: bool) -> None:
        self._transport = transport
        self._name = name
        self._publisher = publisher
        self._latched = latched     # transient local: late joiners outside must get it
        self._outside = 0
        self._asked = -1.0

    def _outside_count(self) -> int:
        now = time.monotonic()
        if now - self._asked >= OUTSIDE_REFRESH_S:
            self._outside = self._publisher.get_subscription_count()
            self._asked = now
        return self._outside

    def publish(self, msg: Any) -> None:
        queue = self._transport.queue
        for callback in self._transport.local[self._name]:
            queue.append((callback, msg))
        self._transport.wake()
        if self._latched or self._outside_count() > 0:
            self._publisher.publish(msg)

    def get_subscription_count(self) -> int:
        return len(self._transport.local[self._name]) + self._publisher.get_subscription_count()

    @property
    def topic_name(self) -> str:
        return self._name


def _depth(qos: QoSProfile | int) -> int:
    return qos if isinstance(qos, int) else qos.depth


class IntraProcessTransport(_Observers):
    """Direct delivery among the nodes of one process; DDS to and from the outside."""

    def __init__(self) -> None:
        super().__init__()
        self.local: dict[str, list] = defaultdict(list)
        self.published: set[str] = set()
        self.queue: deque = deque()
        self._pending: list = []
        self._owner = threading.get_ident()   # the thread that runs the executor
        self._lock = threading.RLock()
        self._finalized = False
        self._by_node: dict[Node, list] = defaultdict(list)   # (topic, callback) per node
        self._fan_outs: list[list] = []                       # readers of shared DDS readers
        self._dds_readers: dict[Node, list] = defaultdict(list)   # made by finalize

    def publisher(self, node: Node, kind: type, topic: str,
                  qos: QoSProfile | int | None = None) -> Any:
        qos = _qos(topic, qos)
        name = node.resolve_topic_name(topic)
        self.published.add(name)
        latched = getattr(qos, 'durability', None) == DurabilityPolicy.TRANSIENT_LOCAL
        return _LocalPublisher(self, name, node.create_publisher(kind, topic, qos), latched)

    def subscribe(self, node: Node, kind: type, topic: str, callback: Callable[[Any], None],
                  qos: QoSProfile | int | None = None, **kwargs: Any) -> Any:
        qos = _qos(topic, qos)
        name = node.resolve_topic_name(topic)
        self._by_node[node].append((name, callback))
        if self._finalized and name not in self.published:
            # Made after the process was wired (a managed node configured again): a topic
            # no node of the process publishes is read from DDS at once.
            return self._reader(node, kind, topic, callback, qos, **kwargs)
        self.local[name].append(callback)
        if not self._finalized:
            self._pending.append((node, kind, topic, callback, qos, kwargs, name))
        return None

    def forget(self, node: Node) -> None:
        """A managed node's cleanup: its direct deliveries end, queued ones to it are
        dropped, and the DDS readers ``finalize`` made for it alone are destroyed. (A
        publisher made after ``finalize`` reaches the process's DDS readers of its topic
        through DDS: correct, only not direct.)"""
        super().forget(node)
        with self._lock:                  # a pacing thread may be draining the queue
            mine = self._by_node.pop(node, [])
            callbacks = [c for _, c in mine]
            for name, callback in mine:
                if callback in self.local.get(name, []):
                    self.local[name].remove(callback)
            for readers in self._fan_outs:
                for callback in callbacks:
                    if callback in readers:
                        readers.remove(callback)
            for reader in self._dds_readers.pop(node, []):
                node.destroy_subscription(reader)
            self._pending = [e for e in self._pending if e[0] is not node]
            kept = [entry for entry in self.queue if entry[0] not in callbacks]
            self.queue.clear()
            self.queue.extend(kept)

    def wake(self) -> None:
        """A message queued by another thread (the realtime plant's pacing thread) is
        delivered at once, in that thread: the executor's thread may be asleep in its wait,
        and the events executor has no guard conditions to wake it."""
        if threading.get_ident() != self._owner:
            self.drain(1 << 30)

    def finalize(self) -> None:
        """After every node is built: DDS subscriptions for topics fed from outside only.

        A topic that several nodes of the process read from outside (``joint_states`` from a
        driver of its own, read by both motor controllers and the pose estimator) gets one
        subscription, of the shallowest of their QoS depths, whose message is handed to each
        reader in turn: one message taken and deserialised per sample, not one per reader.
        """
        outside: dict[str, list] = defaultdict(list)
        for entry in self._pending:
            name, callback = entry[6], entry[3]
            if name not in self.published:
                self.local[name].remove(callback)
                outside[name].append(entry)
        for entries in outside.values():
            node, kind, topic, callback, qos, kwargs, _ = entries[0]
            if len(entries) == 1:
                self._dds_readers[node].append(
                    self._reader(node, kind, topic, callback, qos, **kwargs))
                continue
            readers = [e[3] for e in entries]
            self._fan_outs.append(readers)

            def fan_out(msg: Any, readers: list = readers) -> None:
                for reader in readers:
                    reader(msg)
            qos = min((e[4] for e in entries), key=_depth)
            self._reader(node, kind, topic, fan_out, qos)
        self._pending.clear()
        self._finalized = True

    def drain(self, limit: int) -> int:
        """Deliver up to ``limit`` queued messages; return how many."""
        done = 0
        queue = self.queue
        with self._lock:
            while queue and done < limit:
                callback, msg = queue.popleft()
                callback(msg)
                done += 1
        return done


def spin_composed(executor: Executor, transport: IntraProcessTransport,
                  batch: int = 200) -> None:
    """Run the process: local deliveries in batches, the executor in between, and observer
    messages only when no local delivery is waiting."""
    outbox = transport.outbox
    while running():
        executor.spin_once(timeout_sec=0.0 if transport.queue or len(outbox) else 0.05)
        transport.drain(batch)
        if not transport.queue:
            outbox.flush(BATCH)
