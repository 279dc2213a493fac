"""Drive one controller node from the test: publish its inputs, read its outputs."""

from __future__ import annotations

import contextlib
import subprocess
import sys
import time
from pathlib import Path

import rclpy
import yaml
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, String

from mower_msgs_py import convert, topics
from mower_msgs_py.nodes.qos import profile
from mower_sim.config.files import load_config
from mower_sim.config.graph_parameters import node_parameters

from helpers import OutputWatcher

EXECUTABLES = {'left_motor_controller': ('mower_control', 'motor_controller'),
               'kinematic_controller': ('mower_control', 'kinematic_controller'),
               'sim_plant': ('mower_sim', 'sim_plant'),
               'trajectory_publisher': ('mower_control', 'trajectory_publisher'),
               'right_motor_controller': ('mower_control', 'motor_controller'),
               'pose_estimator': ('mower_control', 'pose_estimator'),
               'mower_graph': ('mower_sim', 'mower_graph'),
               'lifecycle_manager': ('mower_control', 'lifecycle_manager')}


def executable(name: str) -> str:
    from ament_index_python.packages import get_package_prefix
    from mower_sim.graph.processes import ament_prefixes
    import os
    repo = Path(__file__).resolve().parents[2]
    os.environ['AMENT_PREFIX_PATH'] = os.pathsep.join(ament_prefixes(repo))
    package, exe = EXECUTABLES[name]
    return str(Path(get_package_prefix(package)) / 'lib' / package / exe)


def params_file(tmp_path: Path, sets=(), node_sets=None, scenario='circle',
                files=()) -> Path:
    """The merged parameter file of the realtime graph, with node-level overrides."""
    doc = node_parameters(load_config(scenario, 'realizable', params_files=files,
                                      sets=list(sets)), 'realtime', 0)
    for node, values in (node_sets or {}).items():
        doc[f'/**/{node}']['ros__parameters'].update(values)
    path = tmp_path / 'params.yaml'
    path.write_text(yaml.safe_dump(doc))
    return path


def start_node(name: str, params: Path) -> tuple[subprocess.Popen, OutputWatcher]:
    proc = subprocess.Popen([executable(name), '--ros-args', '-r', f'__node:={name}',
                             '--params-file', str(params), '-p', 'use_sim_time:=false'],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    return proc, OutputWatcher(proc)


class Probe:
    """The test's own node: publishes what a node reads, records what it writes."""

    def __init__(self, name='fault_probe') -> None:
        rclpy.init()
        self.node = rclpy.create_node(name)
        n = self.node
        self.joints = n.create_publisher(JointState, topics.JOINT_STATES,
                                         profile(topics.JOINT_STATES))
        self.setpoints = n.create_publisher(JointState, topics.WHEEL_SETPOINTS,
                                            profile(topics.WHEEL_SETPOINTS))
        self.e_stop = n.create_publisher(Bool, topics.E_STOP, profile(topics.E_STOP))
        self.odom = n.create_publisher(Odometry, topics.ODOM, profile(topics.ODOM))
        self.reference = n.create_publisher(Odometry, topics.REFERENCE,
                                            profile(topics.REFERENCE))
        self.voltages: list[tuple[int, float]] = []
        self.wheel_setpoints: list[tuple[int, float, float]] = []
        self.diagnostics: list = []
        self.aborted: list[str] = []
        self.latched: list[bool] = []          # the left motor controller's e-stop latch
        n.create_subscription(JointState, topics.voltage_topic('left'),
                              lambda m: self.voltages.append(
                                  (convert.to_ns(m.header.stamp), m.effort[0])),
                              profile(topics.voltage_topic('left')))
        n.create_subscription(JointState, topics.WHEEL_SETPOINTS,
                              lambda m: self.wheel_setpoints.append(
                                  (convert.to_ns(m.header.stamp), *m.velocity)),
                              profile(topics.WHEEL_SETPOINTS))
        n.create_subscription(DiagnosticArray, '/diagnostics',
                              lambda m: self.diagnostics.extend(m.status), 10)
        latch = topics.e_stop_latched_topic('left')
        n.create_subscription(Bool, latch, lambda m: self.latched.append(bool(m.data)),
                              profile(latch))
        n.create_subscription(String, topics.MISSION_ABORTED,
                              lambda m: self.aborted.append(m.data),
                              profile(topics.MISSION_ABORTED))

    def close(self) -> None:
        self.node.destroy_node()
        rclpy.try_shutdown()

    def spin(self, seconds: float) -> None:
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            rclpy.spin_once(self.node, timeout_sec=0.01)

    def spin_until(self, condition, timeout: float = 30.0) -> None:
        deadline = time.monotonic() + timeout
        while not condition():
            if time.monotonic() > deadline:
                raise AssertionError('condition not met in time')
            rclpy.spin_once(self.node, timeout_sec=0.01)

    def wait_matched(self, *publishers, timeout: float = 30.0) -> None:
        self.spin_until(lambda: all(p.get_subscription_count() > 0 for p in publishers),
                        timeout)
        self.spin(0.3)

    def deliver(self, publisher, msg, timeout: float = 30.0) -> None:
        """Publish ``msg`` and wait until every (reliable) reader acknowledged it."""
        from rclpy.duration import Duration
        publisher.publish(msg)
        assert publisher.wait_for_all_acked(Duration(seconds=timeout)), 'not acknowledged'

    # -- motor controller ------------------------------------------------------------------
    def setpoint(self, stamp_ns: int, left: float, right: float = 0.0,
                 wait: bool = False) -> None:
        """Send a setpoint; ``wait``: until the controller's reader has it."""
        msg = convert.wheel_setpoints(stamp_ns, left, right)
        if wait:
            self.deliver(self.setpoints, msg)
        else:
            self.setpoints.publish(msg)

    def sample(self, stamp_ns: int, speed: float, timeout: float = 2.0) -> float | None:
        """Send an encoder sample; return the voltage answering it (None if none came)."""
        self.joints.publish(convert.wheel_joint_states(stamp_ns, (0.0, 0.0), (speed, 0.0)))
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            rclpy.spin_once(self.node, timeout_sec=0.005)
            for stamp, volts in reversed(self.voltages):
                if stamp == stamp_ns:
                    return volts
        return None

    def last_status(self, name: str):
        for status in reversed(self.diagnostics):
            if status.name == name:
                return status
        return None

    def wait_status(self, name: str, predicate, timeout: float = 15.0):
        """The first diagnostics status of ``name`` (arriving from now on) that fits. Statuses
        come once a second; on a loaded machine the first may take several (discovery of the
        probe's ``/diagnostics`` reader, a node's executor starved by its own work)."""
        start = len(self.diagnostics)
        found = []

        def seen():
            found[:] = [s for s in self.diagnostics[start:] if s.name == name and predicate(s)]
            return bool(found)
        self.spin_until(seen, timeout)
        return found[0]


@contextlib.contextmanager
def running_node(tmp_path: Path, name: str, overrides: dict, ready: str, inputs):
    """Start ``name`` with ``overrides``; yield a Probe matched to it on ``inputs(probe)``."""
    proc, out = start_node(name, params_file(tmp_path, node_sets={name: overrides}))
    probe = Probe()
    try:
        out.wait_for(ready, 60)
        probe.wait_matched(*inputs(probe))
        yield probe
    finally:
        probe.close()
        assert stop_node(proc) == 0, out.text


def values(status) -> dict[str, str]:
    return {kv.key: kv.value for kv in status.values}


def stop_node(proc: subprocess.Popen) -> int:
    import signal
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
    try:
        return proc.wait(15)
    except subprocess.TimeoutExpired:
        proc.kill()
        return proc.wait()


def run(cmd, **kwargs):
    return subprocess.run([sys.executable, *cmd], capture_output=True, text=True, **kwargs)
