"""``mower_graph``: every node of the graph in one process and one executor (``--compose``).

Messages between the nodes of the process are handed over directly (``IntraProcessTransport``);
only what a subscriber outside the process is matched to goes over DDS.

Takes the same ``--ros-args`` as the separate nodes (``--params-file``, ``-r __ns:=``); each
node gets its own name. Optional: ``--no-plant`` before ``--ros-args``.
"""

from __future__ import annotations

import sys

from rclpy.executors import ExternalShutdownException
from rclpy.utilities import remove_ros_args

from mower_msgs_py.nodes.node_main import init, make_executor, release, teardown
from mower_msgs_py.nodes.transport import IntraProcessTransport, spin_composed
from mower_sim.graph import graph_nodes, node_factories


def main(args=None) -> int:
    argv = sys.argv if args is None else args
    own = remove_ros_args(argv)[1:]
    ros_args = argv[argv.index('--ros-args'):] if '--ros-args' in argv else []
    init(argv)
    factories = node_factories()
    nodes = []
    code = 0
    executor = make_executor()
    transport = IntraProcessTransport()
    try:
        for spec in graph_nodes(with_plant='--no-plant' not in own):
            node = factories[spec.executable](
                transport=transport, cli_args=ros_args + ['-r', f'__node:={spec.name}'])
            nodes.append(node)
            executor.add_node(node)
        transport.finalize()
        spin_composed(executor, transport)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ValueError as err:
        print(f'[FATAL] [mower_graph]: {err}', file=sys.stderr, flush=True)
        code = 2
    finally:
        release(executor)
        teardown(nodes)
    return code


if __name__ == '__main__':
    raise SystemExit(main())
