"""The ``main`` of every mower node: init, spin, clean shutdown, exit code on a bad start."""

from __future__ import annotations

import gc
import os
import re
import signal
import sys
import threading
from typing import Callable, Iterable

import rclpy
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from mower_msgs_py.errors import EXIT_BAD_INPUT
from mower_msgs_py.outbox import BATCH, Outbox

RCLError = _rclpy.RCLError          # what rcl raises (rclpy has no public name for it)
# Set by SIGINT/SIGTERM: the spin loop ends, then the nodes are destroyed and rclpy shut
# down in order (a process has one signal state, so this is process-wide by nature).
STOP = threading.Event()


def make_executor() -> Executor:
    """The executor the nodes spin in (see ``spin``)."""
    if os.environ.get('MOWER_EXECUTOR', 'events') == 'events':
        from rclpy.experimental import EventsExecutor
        return EventsExecutor()
    return SingleThreadedExecutor()


def spin(*nodes: Node) -> None:
    """Spin ``nodes`` in one executor until shutdown.

    The events executor (C++ event queue) costs a fraction of the single-threaded
    executor's per-callback overhead; its ``spin()`` hangs in this rclpy build, so it is
    driven by ``spin_once`` in a loop, which also returns promptly on shutdown. Between two
    events the loop publishes a few of the observer messages the nodes queued in their
    transport's outbox (``mower_msgs_py.outbox``): an input that is waiting goes first.
    """
    executor = make_executor()
    for node in nodes:
        executor.add_node(node)
    outboxes: list[Outbox] = []
    for node in nodes:
        transport = getattr(node, 'transport', None)
        if transport is not None and all(transport.outbox is not o for o in outboxes):
            outboxes.append(transport.outbox)
    try:
        while running():
            waiting = any(len(o) for o in outboxes)
            executor.spin_once(timeout_sec=0.0 if waiting else 0.1)
            for outbox in outboxes:
                outbox.flush(BATCH)
    finally:
        release(executor)


def release(executor: Executor) -> None:
    """Take the nodes out of ``executor`` and shut it down, before they are destroyed.

    A node destroyed while an executor still holds it can crash at exit (ros2/rclpy#1644
    for the events executor), and a crashed process leaves its DDS segments in /dev/shm.
    """
    for node in list(executor.get_nodes()):
        executor.remove_node(node)
    executor.shutdown(timeout_sec=1.0)


def init(args: list[str] | None = None) -> None:
    """``rclpy.init`` with a SIGINT/SIGTERM handler that only asks for shutdown.

    rclpy's own handler re-raises KeyboardInterrupt in whatever callback is running, which
    the events executor logs as a fatal callback error; here the spin loop just ends.
    """
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda signum, frame: STOP.set())


def rcl_reason(text: str) -> str:
    """An rcl error as one line, without rcl's source locations (``, at .../parse.c:782``)."""
    return re.sub(r', at \S+:\d+', '', ' '.join(text.split()))


def running() -> bool:
    """True until shutdown or a stop signal."""
    return rclpy.ok() and not STOP.is_set()


def run_process(body: Callable[[list[Node]], None], args: list[str] | None = None,
                label: str = '') -> int:
    """Start rclpy with ``args``, run ``body(nodes)`` (which adds each node it makes to
    ``nodes`` and spins them), and end the process's ROS side cleanly; return the exit code.

    Every node process starts and ends here. A ``ValueError`` raised while a node is built (a
    bad parameter) is logged naming the parameter, ``label`` first, and ends the process with
    code 2 after a clean shutdown. So do command-line arguments rcl refuses (a parameter file
    it cannot parse), as one line.
    """
    prefix = f'[{label}]: ' if label else ''
    try:
        init(args)
    except RCLError as err:
        print(f'[FATAL] {prefix}{rcl_reason(str(err))}', file=sys.stderr, flush=True)
        return EXIT_BAD_INPUT
    nodes: list[Node] = []
    code = 0
    try:
        body(nodes)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ValueError as err:
        print(f'[FATAL] {prefix}{err}', file=sys.stderr, flush=True)
        code = EXIT_BAD_INPUT
    finally:
        teardown(nodes)
    return code


def spin_node(factory: Callable[[], Node], args: list[str] | None = None) -> int:
    """Create the node with ``factory()`` and spin it until shutdown (``run_process``)."""
    def body(nodes: list[Node]) -> None:
        nodes.append(factory())
        spin(nodes[0])
    return run_process(body, args)


def teardown(nodes: Iterable[Node]) -> None:
    """End the process's ROS side so that its DDS participant is gone before Python exits.

    - From here on SIGINT and SIGTERM are ignored: the process is stopping anyway, and a
      second stop request (a launcher stopping the graph after this node failed, a terminal
      Ctrl-C on top of the launcher's) must not kill it halfway through its DDS cleanup,
      which would leave segments in /dev/shm. (Python resets a handler it installed to the
      default during finalization, but leaves SIG_IGN, so the ignore lasts to the end.)
    - A node whose constructor raised (a refused parameter) was never returned, so it cannot
      be destroyed by name; it is garbage, in reference cycles, and keeps the participant
      alive until the cyclic collector runs, which here is made to happen now.
    """
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.SIG_IGN)
    for node in nodes:
        node.destroy_node()
    gc.collect()
    rclpy.try_shutdown()
