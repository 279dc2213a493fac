"""``mower_graph``: several nodes of the graph in one process and one executor.

    mower_graph [--nodes NAME,NAME,...] [--driver MODULE:CLASS] [--no-plant] --ros-args ...

``--nodes`` names the graph nodes to host (default: all five). The wheel loop of ``mower-launch
--compose wheels`` is ``--nodes sim_plant,left_motor_controller, right_motor_controller``: the
plant and both motor controllers in one process, as ros2_control's controller manager hosts the
hardware interface and the controllers, so the 1 kHz loop never crosses a process boundary. On a
robot, ``--driver mypkg.driver:DriverNode`` hosts a hardware driver in the plant's place: a
``rclpy.node.Node`` subclass built as ``DriverNode(transport=..., cli_args=...)`` that meets the
hardware topic contract (docs/hardware.md); it may use the transport's publishers for direct
delivery, or plain rclpy.

Messages between the nodes of the process are handed over directly (``IntraProcessTransport``);
only what a subscriber outside the process is matched to goes over DDS. Takes the same
``--ros-args`` as the separate nodes (``--params-file``, ``-r __ns:=``); each node keeps its
own name.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from rclpy.node import Node
from rclpy.utilities import remove_ros_args

from mower_control._jit import compile_in_this_process
from mower_control.nodes.kinematic_controller import KinematicControllerNode
from mower_control.nodes.motor_controller import MotorControllerNode
from mower_control.nodes.pose_estimator import PoseEstimatorNode
from mower_control.nodes.trajectory_publisher import TrajectoryPublisherNode
from mower_msgs_py.nodes.node_main import make_executor, release, run_process
from mower_msgs_py.nodes.transport import IntraProcessTransport, spin_composed
from mower_sim.config.layouts import GRAPH, graph_nodes
from mower_sim.nodes.sim_plant import SimPlantNode


def node_factories() -> dict[str, type]:
    """``{executable: node class}`` of the graph's nodes, for hosting them in one process."""
    return {'trajectory_publisher': TrajectoryPublisherNode,
            'kinematic_controller': KinematicControllerNode,
            'motor_controller': MotorControllerNode, 'pose_estimator': PoseEstimatorNode,
            'sim_plant': SimPlantNode}


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog='mower_graph', description=__doc__.split('\n\n')[0])
    p.add_argument('--nodes', default='',
                   help='comma-separated graph nodes to host (default: all)')
    p.add_argument('--driver', default='', metavar='MODULE:CLASS',
                   help='a hardware driver node class to host in the plant\'s place')
    p.add_argument('--no-plant', action='store_true', help='leave out sim_plant')
    return p


def load_class(path: str) -> type:
    """``module:Class`` -> the class; ValueError naming what is wrong."""
    module, _, name = path.partition(':')
    if not module or not name:
        raise ValueError(f'--driver {path!r}: expected MODULE:CLASS')
    try:
        return getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError) as err:
        raise ValueError(f'--driver {path!r}: {err}') from None


def driver_problem(path: str) -> str | None:
    """Why ``--driver MODULE:CLASS`` cannot be hosted, found before anything starts: the
    module does not import, the class is missing, or it is no rclpy node."""
    try:
        cls = load_class(path)
    except ValueError as err:
        return str(err)
    except Exception as err:      # noqa: B902 - the user's module failed while importing
        return f'--driver {path!r}: importing it raised {type(err).__name__}: {err}'
    if not (isinstance(cls, type) and issubclass(cls, Node)):
        return f'--driver {path!r}: {cls!r} is not a rclpy.node.Node subclass'
    return None


def _hosted(args: argparse.Namespace) -> list[tuple[str, type]]:
    """(node name, factory) of every node to host, in the graph's order."""
    factories = node_factories()
    known = [n.name for n in GRAPH]
    names = [n for n in args.nodes.split(',') if n] or \
        [n.name for n in graph_nodes(with_plant=not args.no_plant)]
    for name in names:
        if name not in known:
            raise ValueError(f'--nodes: {name!r} is not a node of the graph '
                             f'({", ".join(known)})')
    specs = {n.name: n for n in GRAPH}
    hosted = [(name, factories[specs[name].executable]) for name in known if name in names]
    if args.driver:
        hosted = [(n, f) for n, f in hosted if n != 'sim_plant']
        hosted.append(('driver', load_class(args.driver)))
    return hosted


def main(args: list[str] | None = None) -> int:
    argv = sys.argv if args is None else args
    ros_args = argv[argv.index('--ros-args'):] if '--ros-args' in argv else []

    def host(nodes: list[Node]) -> None:
        # After rclpy started (run_process): rcl has read the ROS arguments, or refused them.
        options = _parser().parse_args(remove_ros_args(argv)[1:])
        executor = make_executor()
        transport = IntraProcessTransport()
        try:
            hosted = _hosted(options)
            if any(name == 'sim_plant' for name, _ in hosted):
                compile_in_this_process()        # a whole simulation: speed over memory (_jit)
            for name, factory in hosted:
                remap = [] if name == 'driver' else ['-r', f'__node:={name}']
                node = factory(transport=transport, cli_args=ros_args + remap)
                nodes.append(node)
                executor.add_node(node)
            transport.finalize()
            spin_composed(executor, transport)
        finally:
            release(executor)
    return run_process(host, argv, 'mower_graph')


if __name__ == '__main__':
    raise SystemExit(main())
