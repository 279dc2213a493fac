"""``mower-launch``: run the node graph, watch it on its topics, report like ``mower-sim``.

Each node of ``graph.GRAPH`` runs as its own process, resolved through the ament index (what
``ros2 run`` does) and started with ``--ros-args --params-file``. The parameter file is the
merge of profile, scenario, ``--params`` files and ``--set`` overrides, validated before any
node starts. The launcher's own monitor node records the controllers' state and the tracking
error from the topics and computes the same metrics and JSON keys as ``mower-sim``.

The run ends when the plant reached the scenario's duration (lockstep), when the wall-clock
duration is over (realtime), when the mission is complete (no plant), or when a node dies
(exit code 1, naming the node and showing its last log lines). SIGINT and SIGTERM are
forwarded to every node.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from mower_control.errors import MowerError, ParameterError
from mower_sim.config import Config, NODE_SETTINGS, load_config
from mower_sim.shm import fastdds_files, remove_zombies
from mower_sim.traces import TraceSet
from mower_sim.graph import COMPOSED, NodeSpec, graph_nodes, namespace_arguments, \
    node_arguments

EXIT_NODE_DIED = 1
EXIT_BAD_CONFIG = 2
STOP_GRACE_S = 10.0
LOG_TAIL_LINES = 15
LOCKSTEP_SYNC_TIMEOUT_S = 30.0


# -- parameters ------------------------------------------------------------------------------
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
                    recording: bool = False, simulated: bool = True) -> dict[str, Any]:
    """The merged ROS 2 parameter file (a mapping) for every node of the graph.

    ``simulated`` False (hardware, ``--no-plant``): every node runs on the wall clock.
    """
    doc: dict[str, Any] = {}
    for name in NODE_SETTINGS:
        values = config.ros_parameters(name)
        values['use_sim_time'] = simulated and name != 'sim_plant'   # the plant is the clock
        lockstep = pacing == 'lockstep'
        if 'synchronous' in values:
            values['synchronous'] = lockstep
        # In lockstep the plant's barrier is the watchdog, and a slow step is no fault: the
        # wall-clock timeouts are off (the stamp-based ones stay on).
        for key in ('feedback_timeout', 'odom_timeout'):
            if key in values and lockstep:
                values[key] = 0.0
        # A synchronous controller waits for the matching input; the plant re-sends what was
        # lost, so waiting long is safe, and giving up early would break determinism on a
        # loaded machine.
        if 'sync_timeout' in values and lockstep:
            values['sync_timeout'] = LOCKSTEP_SYNC_TIMEOUT_S
        if name == 'sim_plant':
            values['pacing'] = pacing
            values['stop_time'] = stop_time if pacing == 'lockstep' else 0.0
            if recording:               # the recorder must hear the plant from step 0
                values['min_encoder_subscribers'] += 1
                values['min_pose_subscribers'] += 1
        # '/**/name' matches the node in any namespace (a plain 'name' means '/name').
        doc[f'/**/{name}'] = {'ros__parameters': _nest(values)}
    return doc


# -- processes -------------------------------------------------------------------------------
def ament_prefixes(repo: Path) -> list[str]:
    """``AMENT_PREFIX_PATH`` plus the workspace of a source checkout (``ros2_ws/install``)."""
    prefixes = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    install = repo / 'ros2_ws' / 'install'
    if install.is_dir():
        for pkg in sorted(install.iterdir()):
            if (pkg / 'share' / 'ament_index').is_dir() and str(pkg) not in prefixes:
                prefixes.append(str(pkg))
    return prefixes


def resolve_executable(spec: NodeSpec) -> str:
    """``<prefix>/lib/<package>/<executable>`` through the ament index, as ``ros2 run``."""
    from ament_index_python.packages import PackageNotFoundError, get_package_prefix
    try:
        prefix = get_package_prefix(spec.package)
    except PackageNotFoundError:
        raise ParameterError(f'package {spec.package!r} is not in the ament index: build the '
                             'workspace (./setup.sh builds ros2_ws/) and source '
                             'ros2_ws/install/setup.bash, or set AMENT_PREFIX_PATH') from None
    exe = Path(prefix) / 'lib' / spec.package / spec.executable
    if not os.access(exe, os.X_OK):
        raise ParameterError(f'{exe} is missing or not executable')
    return str(exe)


class Child:
    """One node process, its log file and how it ended."""

    def __init__(self, spec: NodeSpec, argv: list[str], env: dict[str, str], logdir: Path):
        self.spec = spec
        self.log_path = logdir / f'{spec.name}.log'
        self.log = open(self.log_path, 'w')
        self.was_running = True
        self.proc = subprocess.Popen(argv, env=env, stdout=self.log, stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL)

    def tail(self, lines: int = LOG_TAIL_LINES) -> str:
        if not self.log.closed:
            self.log.flush()
        text = self.log_path.read_text(errors='replace').splitlines()
        return '\n'.join(f'    {line}' for line in text[-lines:])

    def stop(self) -> None:
        self.was_running = self.proc.poll() is None     # else its end is already reported
        if self.was_running:
            self.proc.send_signal(signal.SIGINT)

    def wait(self, deadline: float) -> str | None:
        """Wait for the process to end after ``stop``; escalate to SIGTERM, then SIGKILL.

        Returns None if it ended cleanly, else what went wrong (for the launcher to show):
        a process that needed SIGKILL or died by another signal skipped its DDS cleanup and
        may have left shared-memory segments in /dev/shm.
        """
        problem = None
        try:
            self.proc.wait(max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            problem = 'did not stop after SIGINT'
            self.proc.terminate()
            try:
                self.proc.wait(3.0)
            except subprocess.TimeoutExpired:
                problem += ', nor 3 s after SIGTERM; killed'
                self.proc.kill()        # last resort; may leave /dev/shm segments
                self.proc.wait()
        code = self.proc.returncode
        # 0: stopped; 2: refused its parameters (reported as it happened); -SIGINT: stopped
        # while still importing, before it installed its handler (and had no DDS yet).
        if problem is None and code not in (0, EXIT_BAD_CONFIG, -signal.SIGINT) \
                and self.was_running:
            problem = (f'died by signal {-code}' if code < 0 else f'ended with code {code}') \
                + ' while stopping'
        self.log.close()
        return problem


# -- observation -----------------------------------------------------------------------------
class Recorder:
    """Subscribes to the graph's topics: keeps the state samples by stamp, and with ``bag``
    writes every topic of the suite into a rosbag2 bag."""

    def __init__(self, node, bag=None, namespace: str = '') -> None:
        """``node`` lives in the robot's namespace, so the relative names resolve there."""
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Bool
        from mower_msgs_py import topics
        self.topics = topics
        self.traces = TraceSet()
        self.motor = self.traces.motor
        self.tracking = self.traces.tracking
        self.mission_complete = False
        self.first: tuple[float, int] | None = None      # (wall time, stamp) of samples
        self.last: tuple[float, int] = (0.0, 0)
        self.node = node
        self.bag = bag
        self.matched: dict[str, int] = {}
        self._names: dict[str, str] = {}                  # topic -> name in the bag
        if bag is not None:
            self._record_the_rest(namespace)
        for wheel in topics.WHEELS:
            name = topics.controller_state_topic(wheel)
            self._subscribe(JointState, name, lambda m, w=wheel: self._motor(w, m))
        self._subscribe(JointState, topics.TRACKING_ERROR, self._tracking)
        self._subscribe(Bool, topics.MISSION_COMPLETE, self._done)

    def _bag_name(self, topic: str) -> str:
        """The topic's resolved name (computed once: the node may be gone at the end)."""
        if topic not in self._names:
            self._names[topic] = self.node.resolve_topic_name(topic)
        return self._names[topic]

    def _record_the_rest(self, namespace: str) -> None:
        from mower_sim.bag import RUN_TOPIC, bag_qos
        t = self.topics
        for topic, type_name in t.MESSAGE_TYPES.items():
            qos = t.QOS[topic]
            name = topic
            if topic == t.CLOCK and namespace:
                name = '/' + namespace.strip('/') + '/clock'     # remapped with the robot
            self.bag.add_topic(self._bag_name(name), type_name, bag_qos(
                qos.reliable, qos.transient_local, qos.keep_all, qos.depth))
            if topic in (t.TRACKING_ERROR, t.MISSION_COMPLETE) or \
                    topic in [t.controller_state_topic(w) for w in t.WHEELS]:
                continue                                 # recorded by the typed callbacks
            self.node.create_subscription(
                t.message_class(type_name), name,
                lambda data, n=self._bag_name(name): self._raw(n, data),
                self._reader_qos(qos), raw=True)
        self.bag.add_topic(self._bag_name(RUN_TOPIC), 'std_msgs/msg/String',
                           bag_qos(True, True, False, 1))

    @staticmethod
    def _reader_qos(qos):
        """A reader that matches the writer and keeps everything it is sent."""
        from mower_msgs_py.nodes.qos import profile
        return profile(qos._replace(keep_all=True, depth=1000))

    def write_run_info(self, info: dict) -> None:
        from mower_sim.bag import RUN_TOPIC
        self.bag.write_run_info(self._bag_name(RUN_TOPIC), time.time_ns(), info)

    def _raw(self, name: str, data: bytes) -> None:
        self.bag.write(name, time.time_ns(), data)

    def _subscribe(self, kind, topic, callback) -> None:
        """A monitored topic; when recording, received serialised and written as received
        (rclpy's serialize_message pads its buffer with stray bytes, so nothing is
        re-serialised here)."""
        from rclpy.event_handler import SubscriptionEventCallbacks
        from mower_msgs_py.nodes.qos import profile
        self.matched[topic] = 0

        def on_matched(info, topic=topic):
            self.matched[topic] = info.current_count
        events = SubscriptionEventCallbacks(matched=on_matched)
        if self.bag is None:
            self.node.create_subscription(kind, topic, callback, profile(topic),
                                          event_callbacks=events)
            return
        from rclpy.serialization import deserialize_message
        name = self._bag_name(topic)

        def on_raw(data, kind=kind, name=name):
            self.bag.write(name, time.time_ns(), data)
            callback(deserialize_message(data, kind))
        self.node.create_subscription(kind, topic, on_raw, profile(topic),
                                      event_callbacks=events, raw=True)

    def all_matched(self) -> bool:
        """True once every recorded topic has a matched publisher (nothing will be lost)."""
        return all(count > 0 for count in self.matched.values())

    def _motor(self, wheel, msg) -> None:
        from mower_msgs_py.convert import to_ns
        stamp = to_ns(msg.header.stamp)
        self.traces.add_motor(wheel, stamp, msg.position)
        if wheel == 'left':
            now = time.monotonic()
            if self.first is None:
                self.first = (now, stamp)
            self.last = (now, stamp)

    def stepping_rate(self) -> float:
        """Simulated seconds per wall second from the first to the last sample."""
        if self.first is None or self.last[0] <= self.first[0]:
            return 0.0
        return (self.last[1] - self.first[1]) * 1e-9 / (self.last[0] - self.first[0])

    def _tracking(self, msg) -> None:
        from mower_msgs_py.convert import to_ns
        self.traces.add_tracking(to_ns(msg.header.stamp), msg.position)

    def _done(self, msg) -> None:
        self.mission_complete = self.mission_complete or msg.data

    def latest_time(self) -> float:
        stamps = [max(d) for d in self.motor.values() if d]
        return min(stamps) * 1e-9 if len(stamps) == 2 else 0.0

    def arrays(self, relative: bool = False) -> dict[str, np.ndarray]:
        return self.traces.arrays(relative)


def summary_from_traces(scenario: str, profile: str, config: Config, duration: float,
                        tr: dict[str, np.ndarray]) -> dict[str, Any]:
    """The ``mower-sim`` JSON summary computed from observed traces."""
    from mower_sim.scenarios import score_tracking

    def pair(name):
        return np.stack([tr[f'{name}_left'], tr[f'{name}_right']], axis=1)
    return score_tracking(scenario, profile, config, duration, tr['t_kin'], tr['x_error'],
                          tr['y_error'], tr['heading_error'], tr['t'], pair('voltage'),
                          pair('command_voltage'), pair('speed'))


# -- the run ---------------------------------------------------------------------------------
class Launch:
    """Start, watch and stop one run of the graph."""

    def __init__(self, args) -> None:
        self.args = args
        self.repo = Path(__file__).resolve().parents[3]
        self.children: list[Child] = []
        self.unclean: list[str] = []    # nodes that did not stop cleanly (see Child.wait)
        self.zombies_removed: list[str] = []
        self.stop_signal: int | None = None

    def environment(self) -> dict[str, str]:
        env = dict(os.environ)
        if self.args.domain_id is not None:
            env['ROS_DOMAIN_ID'] = str(self.args.domain_id)
        env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
        env['AMENT_PREFIX_PATH'] = os.pathsep.join(ament_prefixes(self.repo))
        env.setdefault('PYTHONUNBUFFERED', '1')
        env.setdefault('RCUTILS_LOGGING_BUFFERED_STREAM', '0')
        return env

    def _on_signal(self, signum, frame) -> None:
        self.stop_signal = signum

    def run(self) -> int:
        a = self.args
        if a.no_plant:
            a.pacing = 'realtime'       # a robot runs on the wall clock
        config = load_config(a.scenario, a.profile, a.params, a.set)
        from mower_sim.scenarios import tracking_duration
        if config.build('mower_sim').kind != 'tracking':
            raise ParameterError(f'scenario {a.scenario!r} is a speed-loop scenario; the node '
                                 'graph runs tracking scenarios (circle, detour)')
        duration = a.duration if a.duration else tracking_duration(config)
        env = self.environment()
        os.environ.update({k: env[k] for k in ('ROS_DOMAIN_ID', 'AMENT_PREFIX_PATH',
                                               'ROS_AUTOMATIC_DISCOVERY_RANGE') if k in env})
        specs = graph_nodes(with_plant=not a.no_plant)
        executables = {s.name: resolve_executable(s) for s in
                       ([COMPOSED] if a.compose else specs)}
        if a.log_dir:
            workdir = Path(a.log_dir)
            workdir.mkdir(parents=True, exist_ok=True)
        else:
            workdir = Path(tempfile.mkdtemp(prefix='mower-launch-'))
        params_file = workdir / 'parameters.yaml'
        params_file.write_text(yaml.safe_dump(
            node_parameters(config, a.pacing, duration, recording=bool(a.record),
                            simulated=not a.no_plant),
            sort_keys=False))
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, self._on_signal)

        shm_before = fastdds_files()
        import rclpy
        rclpy.init(args=[])
        monitor = rclpy.create_node('mower_launch_monitor',
                                    namespace='/' + a.namespace.strip('/') if a.namespace
                                    else None)
        bag = None
        if a.record:
            from mower_sim.bag import BagWriter
            bag = BagWriter(Path(a.record))
        recorder = Recorder(monitor, bag, a.namespace)
        from mower_msgs_py.nodes.node_main import make_executor, release
        executor = make_executor()
        executor.add_node(monitor)
        code = 0
        try:
            if a.compose:
                # No __node remap here: each node of the process keeps its own name.
                argv = [executables[COMPOSED.name]] + (['--no-plant'] if a.no_plant else []) \
                    + ['--ros-args', '--params-file', str(params_file)] \
                    + namespace_arguments(a.namespace)
                self.children.append(Child(COMPOSED, argv, env, workdir))
                self._yield_cpu()
                code = self.watch(executor, recorder, duration, config)
            else:
                def start(spec):
                    argv = [executables[spec.name]] + node_arguments(spec, str(params_file),
                                                                     a.namespace)
                    self.children.append(Child(spec, argv, env, workdir))
                for spec in specs:
                    if not spec.plant:
                        start(spec)
                # The plant last, once the monitor is matched to every publisher it records:
                # the run then starts with nothing of it lost.
                code = self.wait_matched(executor, recorder)
                if code == 0:
                    for spec in specs:
                        if spec.plant:
                            start(spec)
                    self._yield_cpu()
                    code = self.watch(executor, recorder, duration, config)
        finally:
            self.shutdown()
            release(executor)
            monitor.destroy_node()
            rclpy.try_shutdown()
            self.remove_stale_shm(shm_before)
        if code != 0:
            return code
        traces = recorder.arrays(relative=a.no_plant)
        if bag is not None:
            recorder.write_run_info(self.run_info(duration))
            bag.close()
            print(f'mower-launch: recorded {sum(bag.counts.values())} messages of '
                  f'{len(bag.counts)} topics in {a.record}', file=sys.stderr)
        missing = 0
        if a.pacing == 'lockstep' and not a.no_plant and \
                config.build_settings('sim_plant').faults.drop_fraction == 0.0:
            plant = config.build('sim_plant')
            steps = int(round(duration * 1e9 / plant.period_ns))
            missing = steps - steps % plant.odom_every - len(traces['t'])
            if missing:
                print(f'mower-launch: warning: {missing} motor samples of the run were not '
                      'observed; the metrics leave them out', file=sys.stderr)
        summary = summary_from_traces(a.scenario, a.profile, config, duration, traces)
        summary['graph'] = {'pacing': a.pacing, 'composed': bool(a.compose),
                            'wall_time_s': self.wall_time,
                            'real_time_factor': recorder.stepping_rate(),
                            'motor_samples': int(len(traces['t'])),
                            'missing_motor_samples': int(missing),
                            'tracking_samples': int(len(traces['t_kin'])),
                            'unclean_stops': list(self.unclean),
                            'dev_shm_zombies_removed': len(self.zombies_removed)}
        from mower_sim.report import summary_table, to_jsonable
        summary = to_jsonable(summary)
        print(summary_table(summary))
        if a.json:
            Path(a.json).write_text(json.dumps(summary, indent=2) + '\n')
        if a.traces:
            np.savez(a.traces, **traces)
        return 0

    def run_info(self, duration: float) -> dict:
        """What a bag needs so that ``mower-report`` scores it like this run."""
        a = self.args
        return {'scenario': a.scenario, 'profile': a.profile, 'params': list(a.params),
                'set': list(a.set), 'duration': duration, 'pacing': a.pacing,
                'no_plant': bool(a.no_plant)}

    @staticmethod
    def _yield_cpu() -> None:
        """Lower the monitor's priority below the nodes': it records, they control."""
        try:
            os.nice(5)
        except OSError:
            pass

    def wait_matched(self, executor, recorder: Recorder, timeout: float = 60.0) -> int:
        """Spin the monitor until it is matched to the controllers; 0, or an exit code."""
        deadline = time.monotonic() + timeout
        while not recorder.all_matched():
            executor.spin_once(timeout_sec=0.05)
            code = self.check_children()
            if code is not None:
                return code
            if self.stop_signal is not None:
                return 128 + self.stop_signal
            if time.monotonic() > deadline:
                missing = [t for t, n in recorder.matched.items() if n == 0]
                print(f'mower-launch: no publisher of {", ".join(missing)} after {timeout} s',
                      file=sys.stderr)
                return EXIT_NODE_DIED
        return 0

    def check_children(self) -> int | None:
        """The exit code to end with if a node has died, else None."""
        for child in self.children:
            if child.proc.poll() is not None:
                print(f'mower-launch: node {child.spec.name} exited with code '
                      f'{child.proc.returncode}; its last log lines:\n{child.tail()}',
                      file=sys.stderr)
                return EXIT_BAD_CONFIG if child.proc.returncode == 2 else EXIT_NODE_DIED
        return None

    def watch(self, executor, recorder: Recorder, duration: float, config: Config) -> int:
        import rclpy
        plant = config.build('sim_plant')
        steps = int(round(duration * 1e9 / plant.period_ns))
        steps -= steps % plant.odom_every
        last_motor_ns = (steps - 1) * plant.period_ns
        last_tick_ns = (steps - plant.odom_every) * plant.period_ns
        start = time.monotonic()
        shown = start
        a = self.args
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.05)
            now = time.monotonic()
            if self.stop_signal is not None:
                print(f'mower-launch: signal {self.stop_signal}, stopping', file=sys.stderr)
                self.wall_time = now - start
                return 128 + self.stop_signal
            code = self.check_children()
            if code is not None:
                self.wall_time = now - start
                return code
            if a.pacing == 'lockstep' and not a.no_plant:
                done = (all(last_motor_ns in recorder.motor[w] for w in recorder.motor)
                        and last_tick_ns in recorder.tracking)
            else:
                done = now - start >= duration or recorder.mission_complete
            if done:
                self.wall_time = now - start
                self._progress(recorder.latest_time(), duration, now - start, final=True)
                return 0
            if a.progress and now - shown >= 2.0:
                shown = now
                self._progress(recorder.latest_time(), duration, now - start)
        self.wall_time = time.monotonic() - start
        return 0

    @staticmethod
    def _progress(sim: float, duration: float, wall: float, final: bool = False) -> None:
        rate = sim / wall if wall > 0 else 0.0
        sys.stderr.write(f'\rgraph: {sim:8.2f} / {duration:.2f} s simulated, {rate:5.2f}x '
                         'real time' + ('\n' if final else ''))
        sys.stderr.flush()

    def shutdown(self) -> None:
        """Stop the nodes one at a time, the last started first (the plant, if any).

        One at a time because Fast DDS 2.14 can deadlock a participant being destroyed
        while it handles the removal of a peer's endpoints, that is, when two nodes leave
        at once (seen here: ``destroy_participant`` spinning in ``set_listener`` while the
        discovery thread waits in ``onWriterDiscovery``); such a node then has to be killed.
        """
        for child in reversed(self.children):
            child.stop()
            problem = child.wait(time.monotonic() + STOP_GRACE_S)
            if problem is not None:
                self.unclean.append(child.spec.name)
                print(f'mower-launch: warning: node {child.spec.name} {problem}; its last '
                      f'log lines:\n{child.tail()}', file=sys.stderr)

    def remove_stale_shm(self, before: set[str]) -> None:
        """Remove the Fast DDS files this run made that no live process uses any more.

        Every process of the run has ended, so they are garbage: a node that had to be
        killed leaves its segments, and Fast DDS can leave a port segment behind when a
        participant leaves during discovery (a node refusing its parameters at start).
        Files that were there before the run, or that a live process uses, are kept.
        """
        self.zombies_removed = remove_zombies(among=fastdds_files() - before)
        if self.zombies_removed:
            print(f'mower-launch: removed {len(self.zombies_removed)} stale Fast DDS files of '
                  'this run from /dev/shm', file=sys.stderr)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog='mower-launch', description=__doc__.split('\n\n')[0])
    p.add_argument('--scenario', default='detour', help='circle or detour (default), or a file')
    p.add_argument('--profile', default='realizable', help='realizable (default) or paper')
    p.add_argument('--params', action='append', default=[], metavar='FILE',
                   help='extra ROS 2 parameter file (repeatable; later wins)')
    p.add_argument('--set', action='append', default=[], metavar='NODE.PARAM=VALUE',
                   help='override one parameter (repeatable; "motors." = both motors)')
    p.add_argument('--namespace', default='', help='namespace of every node and topic')
    p.add_argument('--domain-id', type=int, default=None, help='ROS_DOMAIN_ID of the run')
    p.add_argument('--pacing', choices=('lockstep', 'realtime'), default='lockstep')
    p.add_argument('--duration', type=float, default=0.0,
                   help='simulated seconds (lockstep) or wall seconds (realtime); '
                        'default: the scenario\'s, or the whole path')
    p.add_argument('--no-plant', action='store_true',
                   help='start everything but sim_plant (a hardware driver provides it)')
    p.add_argument('--compose', action='store_true',
                   help='all nodes in one process and one executor')
    p.add_argument('--json', metavar='OUT', help='write the metrics as JSON')
    p.add_argument('--traces', metavar='OUT.npz', help='write the observed traces')
    p.add_argument('--record', metavar='DIR',
                   help='write a rosbag2 bag (MCAP) of every topic into DIR (must not exist)')
    p.add_argument('--log-dir', metavar='DIR',
                   help='keep the parameter file and each node\'s log here')
    p.add_argument('--no-progress', dest='progress', action='store_false',
                   help='no progress line on stderr')
    return p


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return Launch(args).run()
    except MowerError as err:
        print(f'mower-launch: error: {err}', file=sys.stderr)
        return EXIT_BAD_CONFIG


if __name__ == '__main__':
    sys.exit(main())
