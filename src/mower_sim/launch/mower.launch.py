"""Jazzy launch file of the mower graph, for users who have launch_ros installed.

    ros2 launch mower_sim mower.launch.py scenario:=detour pacing:=lockstep layout:=wheels

It is built from ``mower_sim.config.graph_parameters.graph_plan``, the very description
``mower-launch`` starts (one source of truth): the scenario and profile are merged and validated,
written to one parameter file, and each process of the layout is started from its package and
executable with that file and the same remaps and watchdog settings. ``plant:=false`` leaves out
the simulated plant (hardware: wall clock, realtime, watchdogs on). The managed nodes that run
alone in their processes are brought up in order by ``lifecycle_manager``, as ``mower-launch``
does itself. Metrics, the monitor and the end-of-mission shutdown are ``mower-launch``'s.
"""

import os
import tempfile

import yaml
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction, RegisterEventHandler
from launch.event_handlers import OnShutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from mower_sim.config.files import load_config
from mower_sim.config.layouts import DEFAULT_LAYOUT, LAYOUTS
from mower_sim.config.graph_parameters import graph_plan
from mower_sim.offline.scenarios import tracking_duration


def _processes(context):
    arg = {name: LaunchConfiguration(name).perform(context) for name in
           ('scenario', 'profile', 'pacing', 'plant', 'namespace', 'layout')}
    with_plant = arg['plant'].lower() in ('true', '1')
    config = load_config(arg['scenario'], arg['profile'])
    handle, path = tempfile.mkstemp(suffix='.yaml', prefix='mower-')
    plan = graph_plan(config, arg['pacing'], with_plant, arg['namespace'], arg['layout'], path,
                      tracking_duration(config))
    with os.fdopen(handle, 'w') as f:
        yaml.safe_dump(plan.parameters, f, sort_keys=False)
    actions = []
    for proc, argv in plan.processes:
        own, ros = argv[:argv.index('--ros-args')], argv[argv.index('--ros-args') + 1:]
        actions.append(Node(package=proc.package, executable=proc.executable,
                            arguments=own, ros_arguments=ros, output='screen'))
    if plan.managed:
        # The managed nodes alone in their processes start unconfigured (autostart false):
        # the lifecycle manager configures them in order, waits for the driver's encoders,
        # then activates them in order.
        ns = arg['namespace'].strip('/')
        actions.append(Node(package='mower_control', executable='lifecycle_manager',
                            arguments=[], output='screen', ros_arguments=[
                                '-p', f'node_names:=[{",".join(plan.managed)}]']
                            + (['-r', f'__ns:=/{ns}'] if ns else [])))
    actions.append(RegisterEventHandler(OnShutdown(on_shutdown=lambda *_: os.remove(path))))
    return actions


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument('scenario', default_value='detour',
                              description='a scenario of config/scenarios (circle, detour, '
                                          'lawn, lawn_hectare, plan, calibrate) or a file'),
        DeclareLaunchArgument('profile', default_value='realizable',
                              choices=['realizable', 'paper'], description='parameter profile'),
        DeclareLaunchArgument('pacing', default_value='lockstep',
                              choices=['lockstep', 'realtime'],
                              description='lockstep (deterministic) or realtime (wall clock); '
                                          'realtime without the plant'),
        DeclareLaunchArgument('plant', default_value='true', choices=['true', 'false'],
                              description='false: no sim_plant, a hardware driver provides '
                                          'joint_states and odom (wall clock, watchdogs on)'),
        DeclareLaunchArgument('namespace', default_value='',
                              description='namespace of every node and topic (/clock too)'),
        DeclareLaunchArgument('layout', default_value=DEFAULT_LAYOUT, choices=list(LAYOUTS),
                              description='processes: one per node; wheels: plant and motor '
                                          'controllers in one process; all: one process'),
        OpaqueFunction(function=_processes),
    ])
