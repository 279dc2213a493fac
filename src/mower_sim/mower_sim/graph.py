"""The node graph: which nodes run, from which package and executable (one source of truth).

``mower-launch`` starts these as processes (or, with ``--compose``, in one process), and
``launch/mower.launch.py`` builds its ``launch_ros`` actions from the same list.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class NodeSpec:
    """One node of the graph."""

    name: str            # node name = its block in the parameter files
    package: str
    executable: str
    plant: bool = False  # the simulated robot (left out with --no-plant, for hardware)


GRAPH: tuple[NodeSpec, ...] = (
    NodeSpec('trajectory_publisher', 'mower_control', 'trajectory_publisher'),
    NodeSpec('kinematic_controller', 'mower_control', 'kinematic_controller'),
    NodeSpec('left_motor_controller', 'mower_control', 'motor_controller'),
    NodeSpec('right_motor_controller', 'mower_control', 'motor_controller'),
    NodeSpec('sim_plant', 'mower_sim', 'sim_plant', plant=True),
)
COMPOSED = NodeSpec('mower_graph', 'mower_sim', 'mower_graph')


def graph_nodes(with_plant: bool = True) -> list[NodeSpec]:
    """The nodes to start (without the plant for a hardware run)."""
    return [n for n in GRAPH if with_plant or not n.plant]


def namespace_arguments(namespace: str) -> list[str]:
    """Remappings that put a whole robot under ``namespace``.

    Relative topics follow ``__ns``; ``/clock`` is absolute (rclpy's time source reads it), so
    it is remapped too: two simulated mowers in one domain each keep their own time.
    """
    if not namespace:
        return []
    ns = '/' + namespace.strip('/')
    return ['-r', f'__ns:={ns}', '-r', f'/clock:={ns}/clock']


def node_arguments(spec: NodeSpec, params_file: str, namespace: str = '') -> list[str]:
    """The ``--ros-args`` of one node: its name, namespace and the parameter file."""
    return ['--ros-args', '-r', f'__node:={spec.name}', *namespace_arguments(namespace),
            '--params-file', params_file]


def node_factories():
    """``{executable: node class}``, for running the graph in one process."""
    from mower_control.nodes.kinematic_controller import KinematicControllerNode
    from mower_control.nodes.motor_controller import MotorControllerNode
    from mower_control.nodes.trajectory_publisher import TrajectoryPublisherNode
    from mower_sim.nodes.sim_plant import SimPlantNode
    return {'trajectory_publisher': TrajectoryPublisherNode,
            'kinematic_controller': KinematicControllerNode,
            'motor_controller': MotorControllerNode, 'sim_plant': SimPlantNode}
