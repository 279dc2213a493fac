"""``mower_graph``: every node of the graph in one process and one executor (``--compose``).

Takes the same ``--ros-args`` as the separate nodes (``--params-file``, ``-r __ns:=``); each
node gets its own name. Optional: ``--no-plant`` before ``--ros-args``.
"""

from __future__ import annotations

import sys

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.utilities import remove_ros_args

from mower_sim.graph import graph_nodes, node_factories


def main(args=None) -> int:
    argv = sys.argv if args is None else args
    own = remove_ros_args(argv)[1:]
    ros_args = argv[argv.index('--ros-args'):] if '--ros-args' in argv else []
    rclpy.init(args=argv)
    factories = node_factories()
    nodes = []
    code = 0
    executor = SingleThreadedExecutor()
    try:
        for spec in graph_nodes(with_plant='--no-plant' not in own):
            node = factories[spec.executable](cli_args=ros_args + ['-r', f'__node:={spec.name}'])
            nodes.append(node)
            executor.add_node(node)
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ValueError as err:
        print(f'[FATAL] [mower_graph]: {err}', file=sys.stderr, flush=True)
        code = 2
    finally:
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
    return code


if __name__ == '__main__':
    raise SystemExit(main())
