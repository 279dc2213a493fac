"""The graph's merged parameter file: one mapping for every node, from a validated config.

``mower-launch`` writes it for its processes and ``launch/mower.launch.py`` for its
``launch_ros`` actions, so both start the nodes with the same values. On top of the files, the
pacing decides a few values (lockstep turns the wall-clock watchdogs off, since the plant's
barrier is the watchdog there); each value it replaces is reported (``overrides``).
No rclpy here.
"""

from __future__ import annotations

from typing import Any, NamedTuple

from mower_control.supervision.node_settings import MANAGED_NODES
from mower_sim.config.files import ESTIMATOR, Config, NODE_SETTINGS, sensing_enabled
from mower_sim.config.layouts import (EXCITER, ProcessSpec, node_arguments, process_arguments,
                                      processes)

LOCKSTEP_SYNC_TIMEOUT_S = 30.0


def _nest(flat: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in flat.items():
        node = out
        *head, last = key.split('.')
        for part in head:
            node = node.setdefault(part, {})
        node[last] = value
    return out


def node_parameters(config: Config, pacing: str, stop_time: float,
                    recording: bool = False, simulated: bool = True,
                    monitored: bool = False,
                    overrides: dict[str, list[str]] | None = None) -> dict[str, Any]:
    """The merged ROS 2 parameter file (a mapping) for every node of the graph.

    ``simulated`` False (hardware, ``--no-plant``): every node runs on the wall clock.
    ``monitored``: the launcher's monitor watches the run; the plant waits for it at the
    start, and in lockstep it is part of the plant's barrier (``mower_sim.plant.lockstep``).
    ``overrides``: if given, receives each value of the parameter files that the pacing
    replaces, as ``{'key: file value -> value (why)': [nodes]}``, for the launcher to say so.
    """
    doc: dict[str, Any] = {}
    lockstep = pacing == 'lockstep'
    sensing = config.build('sim_plant').sensing

    def override(name: str, values: dict[str, Any], key: str, value: Any, why: str) -> None:
        if key in values:
            if overrides is not None and values[key] != value:
                change = f'{key}: {values[key]!r} -> {value!r} ({why})'
                overrides.setdefault(change, []).append(name)
            values[key] = value

    for name in NODE_SETTINGS:
        values = config.ros_parameters(name)
        values['use_sim_time'] = simulated and name != 'sim_plant'   # the plant is the clock
        override(name, values, 'synchronous', lockstep, f'{pacing} pacing')
        if lockstep:
            # The plant's barrier is the watchdog, and a slow step is no fault: the wall-clock
            # timeouts are off (the stamp-based ones stay on).
            for key in ('feedback_timeout', 'odom_timeout', 'sensor_timeout'):
                override(name, values, key, 0.0, 'lockstep: the plant is the watchdog')
            # A synchronous controller waits for the matching input; the plant re-sends what
            # was lost, so waiting long is safe, and giving up early would break determinism
            # on a loaded machine.
            override(name, values, 'sync_timeout', LOCKSTEP_SYNC_TIMEOUT_S,
                     'lockstep: inputs are re-sent, never given up on')
        if name == ESTIMATOR and sensing.enabled:
            # A synchronous estimator awaits each of the simulated receiver's messages.
            values['sync_fix_rate'] = sensing.gnss_rate
            values['sync_fix_latency'] = sensing.gnss_latency
        if name == 'sim_plant':
            values['pacing'] = pacing
            if sensing.enabled:          # the estimator reads the encoders too
                values['min_encoder_subscribers'] += 1
            values['stop_time'] = stop_time if pacing == 'lockstep' else 0.0
            if recording:               # the recorder must hear the plant from step 0
                values['min_encoder_subscribers'] += 1
                values['min_pose_subscribers'] += 1
            values['observers'] = 1 if monitored else 0
        # '/**/name' matches the node in any namespace (a plain 'name' means '/name').
        doc[f'/**/{name}'] = {'ros__parameters': _nest(values)}
    return doc


class GraphPlan(NamedTuple):
    """What a launcher starts: the parameter file's content and each process's arguments."""

    pacing: str                                        # realtime when there is no plant
    parameters: dict[str, Any]                         # the file for --params-file
    processes: list[tuple[ProcessSpec, list[str]]]     # arguments after the executable
    # The managed nodes each alone in its process, in bring-up order: started with
    # autostart false, a manager configures and activates them (in a composed process the
    # nodes bring themselves up, in the graph's order, before the process is wired).
    managed: tuple[str, ...] = ()


def graph_plan(config: Config, pacing: str, with_plant: bool, namespace: str, layout: str,
               params_file: str, duration: float, recording: bool = False,
               monitored: bool = False,
               overrides: dict[str, list[str]] | None = None) -> GraphPlan:
    """The one description both launchers start (``mower-launch`` and
    ``launch/mower.launch.py``): parameters, remaps and watchdog settings for every
    combination of plant, pacing, namespace and layout. ``params_file`` is where the caller
    writes ``parameters``."""
    pacing = pacing if with_plant else 'realtime'      # a robot runs on the wall clock
    parameters = node_parameters(config, pacing, duration, recording=recording,
                                 simulated=with_plant, monitored=monitored,
                                 overrides=overrides)
    procs = processes(layout, with_plant, with_estimator(config, with_plant))
    managed = tuple(name for name in MANAGED_NODES
                    if any(not p.composed and p.nodes == (name,) for p in procs))
    for name in managed:
        parameters[f'/**/{name}']['ros__parameters']['autostart'] = False
    return GraphPlan(pacing, parameters,
                     [(proc, process_arguments(proc, params_file, namespace)) for proc in procs],
                     managed)


def with_estimator(config: Config, with_plant: bool) -> bool:
    """The pose estimator runs where the pose comes from sensors: a robot (its driver
    publishes gnss/fix), or a simulation with sensing."""
    return not with_plant or sensing_enabled(config)


def calibration_plan(config: Config, namespace: str, params_file: str,
                     recording: bool = False) -> GraphPlan:
    """The calibrate scenario's graph: ``motor_exciter`` alone, on the robot's wall clock
    (the robot, or the hardware emulator, is the rest). ``recording``: the sequence waits for
    the recorder too, so the bag holds it from its first sample."""
    values = config.ros_parameters(EXCITER.name)
    values['use_sim_time'] = False
    if recording:
        values['wait_for_subscribers'] = max(values['wait_for_subscribers'], 2)
    proc = ProcessSpec(EXCITER.name, EXCITER.package, EXCITER.executable, (EXCITER.name,),
                       False)
    return GraphPlan('realtime', {f'/**/{EXCITER.name}': {'ros__parameters': _nest(values)}},
                     [(proc, node_arguments(EXCITER, params_file, namespace))])
