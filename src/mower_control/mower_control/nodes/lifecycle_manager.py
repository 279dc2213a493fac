"""``lifecycle_manager``: bring the managed nodes up in order, as Nav2's lifecycle manager does.

    ros2 run mower_control lifecycle_manager --ros-args -p node_names:="['pose_estimator',
        'kinematic_controller', 'left_motor_controller', 'right_motor_controller']"

Each node of ``node_names`` (started with ``autostart:=false``) is configured through its
``~/change_state``, in the order given; then, once the driver publishes ``driver_topic`` (the
simulated plant or the robot's hardware driver: the encoders), each is activated in the same
order, so that no controller is live before its parameters and its driver are. A node that
fails a transition, or whose service does not answer within ``timeout``, is named and the
manager ends with code 2; the others are left as they are (inactive: no output). On success
the manager ends with code 0.

``mower-launch`` runs the same steps in its own process (``bring_up``) and starts the driver
between them; the launch file starts this executable beside the nodes.
"""

from __future__ import annotations

import sys
import time
from typing import Any, Callable

from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState, GetState
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node

from mower_control.supervision.node_settings import MANAGED_NODES
from mower_msgs_py.errors import EXIT_BAD_INPUT
from mower_msgs_py.nodes.node_main import make_executor, release, run_process, running

TRANSITIONS = {'configure': Transition.TRANSITION_CONFIGURE,
               'activate': Transition.TRANSITION_ACTIVATE,
               'deactivate': Transition.TRANSITION_DEACTIVATE,
               'cleanup': Transition.TRANSITION_CLEANUP}
SERVICE_TIMEOUT_S = 60.0          # a node's process starting on a slow machine


class TransitionFailed(Exception):
    """A managed node refused a transition or did not answer: the message names it."""


# Where each transition leads (the lifecycle's primary states).
GOAL = {'configure': 'inactive', 'activate': 'active', 'deactivate': 'inactive',
        'cleanup': 'unconfigured'}
# A response not come after this long is asked again. A service can be ready to a client
# before its response reaches the client (the response path matches later), and then that
# one response is lost; the node's state says whether the request itself was carried out.
RETRY_S = 5.0


# What ``_call`` returns when a response was lost but its request was carried out.
CARRIED_OUT = object()


def _call(client: Any, request: Any, spin: Callable[[], None], deadline: float,
          carried_out: Callable[[], bool] | None = None) -> Any:
    """The response to ``request``, asked again every ``RETRY_S``; None at ``deadline``.
    ``carried_out()``, asked when a response has not come, says whether the request took
    effect all the same (then ``CARRIED_OUT`` is returned, and it is not asked again)."""
    while time.monotonic() < deadline:
        future = client.call_async(request)
        asked = time.monotonic()
        while not future.done() and time.monotonic() - asked < RETRY_S and \
                time.monotonic() < deadline:
            spin()
        if future.done():
            return future.result()
        client.remove_pending_request(future)
        if carried_out is not None and carried_out():
            return CARRIED_OUT
    return None


def change_state(node: Node, names: list[str], transition: str,
                 spin: Callable[[], None], timeout: float = SERVICE_TIMEOUT_S) -> None:
    """Ask each node of ``names`` (relative to ``node``'s namespace), in order, for
    ``transition``; ``spin()`` serves ``node`` once (the caller's executor, which may also
    watch its processes and raise). A lost response is made up for by the node's state
    (``~/get_state``): the transition is not asked twice once it took place. Raises
    ``TransitionFailed`` naming the first node that refused it or did not answer within
    ``timeout`` [s]."""
    for name in names:
        client = node.create_client(ChangeState, f'{name}/change_state')
        state = node.create_client(GetState, f'{name}/get_state')
        try:
            deadline = time.monotonic() + timeout
            while not (client.service_is_ready() and state.service_is_ready()):
                if time.monotonic() > deadline:
                    raise TransitionFailed(f'{name}: no ~/change_state service within '
                                           f'{timeout:.0f} s ({transition})')
                spin()

            def reached() -> bool:
                now = _call(state, GetState.Request(), spin, deadline)
                return now is not None and now.current_state.label == GOAL[transition]
            request = ChangeState.Request(transition=Transition(id=TRANSITIONS[transition]))
            response = _call(client, request, spin, deadline, reached)
            if response is None:
                raise TransitionFailed(f'{name}: {transition} not answered within '
                                       f'{timeout:.0f} s')
            if response is not CARRIED_OUT and not response.success:
                raise TransitionFailed(f'{name}: {transition} failed (its log says why)')
        finally:
            node.destroy_client(client)
            node.destroy_client(state)


def wait_for_driver(node: Node, topic: str, spin: Callable[[], None],
                    timeout: float = SERVICE_TIMEOUT_S) -> None:
    """Until a publisher of ``topic`` (the driver's encoders) is discovered."""
    deadline = time.monotonic() + timeout
    while node.count_publishers(topic) == 0:
        if time.monotonic() > deadline:
            raise TransitionFailed(f'no driver: nothing publishes {topic} after '
                                   f'{timeout:.0f} s')
        spin()


def main(args: list[str] | None = None) -> int:
    code = 0

    def body(nodes: list[Node]) -> None:
        nonlocal code
        node = Node('lifecycle_manager')
        nodes.append(node)
        names = list(node.declare_parameter(
            'node_names', list(MANAGED_NODES),
            ParameterDescriptor(description='the managed nodes, in bring-up order')).value)
        topic = node.declare_parameter(
            'driver_topic', 'joint_states',
            ParameterDescriptor(description='activate once this topic has a publisher (the '
                                            'driver); empty: do not wait')).value
        timeout = node.declare_parameter(
            'timeout', SERVICE_TIMEOUT_S,
            ParameterDescriptor(description='s to wait for each node and the driver')).value
        executor = make_executor()
        executor.add_node(node)

        def spin() -> None:
            if not running():
                raise TransitionFailed('stopped')
            executor.spin_once(timeout_sec=0.05)
        try:
            change_state(node, names, 'configure', spin, timeout)
            if topic:
                wait_for_driver(node, topic, spin, timeout)
            change_state(node, names, 'activate', spin, timeout)
            node.get_logger().info(f'active: {", ".join(names)}')
        except TransitionFailed as err:
            print(f'[FATAL] [lifecycle_manager]: {err}', file=sys.stderr, flush=True)
            code = EXIT_BAD_INPUT
        finally:
            release(executor)
    result = run_process(body, args, 'lifecycle_manager')
    return result or code


if __name__ == '__main__':
    raise SystemExit(main())
