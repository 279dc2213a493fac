"""Jazzy launch file of the mower graph, for users who have launch_ros installed.

    ros2 launch mower_sim mower.launch.py scenario:=detour profile:=realizable pacing:=lockstep

It is built from ``mower_sim.graph.GRAPH`` and ``mower_sim.launcher.node_parameters``, the very
description and parameter merge ``mower-launch`` uses (one source of truth): the scenario and
profile are merged and validated, written to one parameter file, and each node of the graph is
started from its package and executable with that file. ``plant:=false`` leaves out the
simulated plant (hardware). Metrics and the end-of-mission shutdown are ``mower-launch``'s.
"""

import tempfile

import yaml
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from mower_sim.config import load_config
from mower_sim.graph import graph_nodes
from mower_sim.launcher import node_parameters
from mower_sim.scenarios import tracking_duration


def _nodes(context):
    scenario = LaunchConfiguration('scenario').perform(context)
    profile = LaunchConfiguration('profile').perform(context)
    pacing = LaunchConfiguration('pacing').perform(context)
    with_plant = LaunchConfiguration('plant').perform(context).lower() in ('true', '1')
    config = load_config(scenario, profile)
    params = node_parameters(config, pacing, tracking_duration(config))
    path = tempfile.NamedTemporaryFile('w', suffix='.yaml', delete=False, prefix='mower-')
    yaml.safe_dump(params, path, sort_keys=False)
    path.close()
    return [Node(package=spec.package, executable=spec.executable, name=spec.name,
                 namespace=LaunchConfiguration('namespace'), parameters=[path.name],
                 output='screen')
            for spec in graph_nodes(with_plant)]


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument('scenario', default_value='detour'),
        DeclareLaunchArgument('profile', default_value='realizable'),
        DeclareLaunchArgument('pacing', default_value='lockstep'),
        DeclareLaunchArgument('plant', default_value='true'),
        DeclareLaunchArgument('namespace', default_value=''),
        OpaqueFunction(function=_nodes),
    ])
