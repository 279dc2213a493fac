"""The node graph: which nodes run, from which package and executable (one source of truth).

``mower-launch`` starts these as processes (or, with ``--compose``, in one process), and
``launch/mower.launch.py`` builds its ``launch_ros`` actions from the same list.
"""

from __future__ import annotations

import re
from dataclasses import dataclass


@dataclass(frozen=True)
class NodeSpec:
    """One node of the graph."""

    name: str            # node name = its block in the parameter files
    package: str
    executable: str
    plant: bool = False  # the simulated robot (left out with --no-plant, for hardware)
    estimator: bool = False  # runs where the pose comes from sensors (sensing, a robot)


GRAPH: tuple[NodeSpec, ...] = (
    NodeSpec('trajectory_publisher', 'mower_control', 'trajectory_publisher'),
    NodeSpec('pose_estimator', 'mower_control', 'pose_estimator', estimator=True),
    NodeSpec('kinematic_controller', 'mower_control', 'kinematic_controller'),
    NodeSpec('left_motor_controller', 'mower_control', 'motor_controller'),
    NodeSpec('right_motor_controller', 'mower_control', 'motor_controller'),
    NodeSpec('sim_plant', 'mower_sim', 'sim_plant', plant=True),
)
COMPOSED = NodeSpec('mower_graph', 'mower_sim', 'mower_graph')
# The calibrate scenario runs this instead of the graph (against a robot or an emulator).
EXCITER = NodeSpec('motor_exciter', 'mower_control', 'motor_exciter')
# The wheel loop: the plant (or a hardware driver), the pose estimator where there is one
# (it reads the 1 kHz encoders, as ros2_control's diff_drive_controller computes odometry in
# the controller manager) and both motor controllers.
WHEEL_LOOP = ('sim_plant', 'pose_estimator', 'left_motor_controller', 'right_motor_controller')
LAYOUTS = ('processes', 'wheels', 'all')
# Simulation's fastest layout, what mower-launch runs unless told; on a robot, wheels
# (docs/node_graph.md, "Layouts").
DEFAULT_LAYOUT = 'all'


@dataclass(frozen=True)
class ProcessSpec:
    """One process of a layout: a node's own executable, or ``mower_graph`` hosting several."""

    name: str                   # log file and messages; the node name for a single node
    package: str
    executable: str
    nodes: tuple[str, ...]      # graph nodes it runs
    composed: bool              # True: mower_graph with --nodes (keeps each node's name)

    @property
    def plant(self) -> bool:
        return 'sim_plant' in self.nodes


def graph_nodes(with_plant: bool = True, with_estimator: bool = False) -> list[NodeSpec]:
    """The nodes to start: without the plant for a hardware run, with the pose estimator
    where the pose comes from sensors (a simulation with sensing, or a robot)."""
    return [n for n in GRAPH if (with_plant or not n.plant)
            and (with_estimator or not n.estimator)]


def processes(layout: str, with_plant: bool = True,
              with_estimator: bool = False) -> list[ProcessSpec]:
    """The processes of a layout, in start order (the one with the plant last).

    - ``processes``: one process per node (``ros2 run`` each);
    - ``wheels``: the plant, the estimator and both motor controllers in one process
      (``wheel_loop``, the layout of ros2_control's controller manager: the 1 kHz loop never
      crosses a process boundary), the kinematic controller and the trajectory publisher in
      their own;
    - ``all``: every node in one process (``mower_graph``).

    The pose estimator, where there is one, is part of the wheel loop.
    """
    if layout not in LAYOUTS:
        raise ValueError(f'layout {layout!r}: one of {", ".join(LAYOUTS)}')
    nodes = graph_nodes(with_plant, with_estimator)
    if layout == 'processes':
        return [ProcessSpec(n.name, n.package, n.executable, (n.name,), False) for n in nodes]
    if layout == 'all':
        return [ProcessSpec(COMPOSED.name, COMPOSED.package, COMPOSED.executable,
                            tuple(n.name for n in nodes), True)]
    alone = [ProcessSpec(n.name, n.package, n.executable, (n.name,), False)
             for n in nodes if n.name not in WHEEL_LOOP]
    wheel_nodes = tuple(n.name for n in nodes if n.name in WHEEL_LOOP)
    return alone + [ProcessSpec('wheel_loop', COMPOSED.package, COMPOSED.executable,
                                wheel_nodes, True)]


def process_arguments(proc: ProcessSpec, params_file: str, namespace: str = '') -> list[str]:
    """The command-line arguments (after the executable) of one process of a layout."""
    if not proc.composed:
        spec = next(n for n in GRAPH if n.name == proc.name)
        return node_arguments(spec, params_file, namespace)
    # No __node remap for a composed process: each of its nodes keeps its own name.
    return ['--nodes', ','.join(proc.nodes), '--ros-args', '--params-file', params_file,
            *namespace_arguments(namespace)]


def namespace_problem(namespace: str) -> str | None:
    """Why ``namespace`` is no valid ROS 2 namespace (rmw's rules), None if it is one:
    tokens of letters, digits and underscores, none starting with a digit, separated by single
    slashes."""
    body = namespace.strip('/')
    if not body:
        return None                          # none, or the root namespace
    if '//' in namespace:
        return 'contains "//"'
    for token in body.split('/'):
        if not re.fullmatch(r'[A-Za-z_][A-Za-z0-9_]*', token):
            return (f'token {token!r} must be letters, digits and underscores, not starting '
                    'with a digit')
    if len(namespace) > 255:
        return 'longer than 255 characters'
    return None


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
