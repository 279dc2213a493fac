"""The ``main`` of every mower node: init, spin, clean shutdown, exit code on a bad start."""

from __future__ import annotations

import os
import sys

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

EXIT_BAD_PARAMETERS = 2


def make_executor():
    """The executor the nodes spin in (see ``spin``)."""
    if os.environ.get('MOWER_EXECUTOR', 'events') == 'events':
        from rclpy.experimental import EventsExecutor
        return EventsExecutor()
    return SingleThreadedExecutor()


def spin(*nodes) -> None:
    """Spin ``nodes`` in one executor until shutdown.

    The events executor (C++ event queue) costs a fraction of the single-threaded
    executor's per-callback overhead; its ``spin()`` hangs in this rclpy build, so it is
    driven by ``spin_once`` in a loop, which also returns promptly on shutdown.
    """
    executor = make_executor()
    for node in nodes:
        executor.add_node(node)
    while rclpy.ok():
        executor.spin_once(timeout_sec=0.1)


def spin_node(factory, args=None) -> int:
    """Create the node with ``factory()``, spin it until shutdown; return the exit code.

    A ``ValueError`` raised while the node is built (a bad parameter) is logged naming the
    parameter and ends the process with code 2, after a clean shutdown.
    """
    rclpy.init(args=args)
    node = None
    code = 0
    try:
        node = factory()
        spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ValueError as err:
        print(f'[FATAL] {err}', file=sys.stderr, flush=True)
        code = EXIT_BAD_PARAMETERS
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return code
