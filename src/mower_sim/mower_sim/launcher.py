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
from mower_sim.lockstep import OBSERVER_WINDOW
from mower_sim.realtime import NOT_KEEPING_UP
from mower_sim.graph import LAYOUTS, NodeSpec, ProcessSpec, process_arguments, processes

EXIT_NODE_DIED = 1
EXIT_BAD_CONFIG = 2
EXIT_INCOMPLETE = 3     # the run could not keep up, or its metrics rest on incomplete data
# Realtime: the monitor must hold at least this fraction of the controller states offered up
# to its last one (it is not part of any barrier there, so a busy machine costs samples).
REALTIME_MIN_OBSERVED = 0.95
CHILD_POLL_S = 0.05               # how often the monitor loop asks whether a node died
REALTIME_START_TIMEOUT_S = 90.0   # the plant's start_timeout (30 s) on a slow machine, and more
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
                    recording: bool = False, simulated: bool = True,
                    monitored: bool = False,
                    overrides: dict[str, list[str]] | None = None) -> dict[str, Any]:
    """The merged ROS 2 parameter file (a mapping) for every node of the graph.

    ``simulated`` False (hardware, ``--no-plant``): every node runs on the wall clock.
    ``monitored``: the launcher's monitor watches the run; the plant waits for it at the
    start, and in lockstep it is part of the plant's barrier (``mower_sim.lockstep``).
    ``overrides``: if given, receives each value of the parameter files that the pacing
    replaces, as ``{'key: file value -> value (why)': [nodes]}``, for the launcher to say so.
    """
    doc: dict[str, Any] = {}
    lockstep = pacing == 'lockstep'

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
            for key in ('feedback_timeout', 'odom_timeout'):
                override(name, values, key, 0.0, 'lockstep: the plant is the watchdog')
            # A synchronous controller waits for the matching input; the plant re-sends what
            # was lost, so waiting long is safe, and giving up early would break determinism
            # on a loaded machine.
            override(name, values, 'sync_timeout', LOCKSTEP_SYNC_TIMEOUT_S,
                     'lockstep: inputs are re-sent, never given up on')
        if name == 'sim_plant':
            values['pacing'] = pacing
            values['stop_time'] = stop_time if pacing == 'lockstep' else 0.0
            if recording:               # the recorder must hear the plant from step 0
                values['min_encoder_subscribers'] += 1
                values['min_pose_subscribers'] += 1
            values['observers'] = 1 if monitored else 0
        # '/**/name' matches the node in any namespace (a plain 'name' means '/name').
        doc[f'/**/{name}'] = {'ros__parameters': _nest(values)}
    return doc


# -- figures of a run ------------------------------------------------------------------------
def peak_rss_mb(pid: int) -> float | None:
    """Peak resident memory [MB] of a live process (VmHWM), None if it is gone."""
    try:
        for line in Path(f'/proc/{pid}/status').read_text().splitlines():
            if line.startswith('VmHWM:'):
                return round(int(line.split()[1]) / 1024.0, 1)
    except OSError:
        pass
    return None


def observed_completeness(traces: dict[str, np.ndarray], period_ns: int, odom_every: int,
                          duration: float | None, lost: int = 0) -> dict[str, Any]:
    """How much of the run the monitor holds.

    - Lockstep (``duration`` given): every motor step and every odometry tick of the run.
    - Realtime: ``lost``, the controller states up to the last one the monitor holds that it
      does not hold, by their ``sequence`` channel (``TraceSet.states_lost``); a sample no
      controller answered is the plant's to count (``mower_sim.realtime``), and the tracking
      samples are not counted (their rate is the positioning system's).
    """
    t, t_kin = traces['t'], traces['t_kin']
    if duration is not None:
        steps = int(round(duration * 1e9 / period_ns))
        steps -= steps % odom_every
        expected, expected_kin = steps, steps // odom_every
        missing, missing_kin = expected - len(t), expected_kin - len(t_kin)
    else:
        missing, missing_kin = lost, 0
        expected = len(t) + missing
    return {'motor_samples': int(len(t)), 'expected_motor_samples': int(expected),
            'missing_motor_samples': int(missing), 'tracking_samples': int(len(t_kin)),
            'missing_tracking_samples': int(missing_kin),
            'observed_fraction': len(t) / expected if expected else 1.0}


def realtime_figures(monitor) -> dict[str, Any]:
    """What the realtime plant last said on /diagnostics about keeping up."""
    plant = [name for name in monitor.status if name.rsplit('/', 1)[-1] == 'sim_plant']
    if not plant:
        return {'keeping_up': 'unknown', 'problem': 'no diagnostics from sim_plant'}
    _, message, values = monitor.status[plant[0]]
    out: dict[str, Any] = {}
    for key in ('samples_published', 'samples_answered', 'samples_answered_late',
                'samples_unanswered', 'answered_fraction', 'sim_time_slip_s',
                'slip_fraction', 'latency_p50_us', 'latency_p99_us', 'latency_max_us'):
        if key in values:
            out[key] = float(values[key])
    # The plant's figures are over the whole run so far: its last word is the verdict.
    out['keeping_up'] = values.get('keeping_up', 'unknown')
    if message.startswith(NOT_KEEPING_UP):
        out['problem'] = message[len(NOT_KEEPING_UP):]
    out['worst_status'] = monitor.worst[plant[0]][1]
    return out


def _reached(stamp: int | None, bound: int) -> bool:
    return stamp is not None and stamp >= bound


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


def resolve_executable(spec: NodeSpec | ProcessSpec) -> str:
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

    def __init__(self, spec: NodeSpec | ProcessSpec, argv: list[str], env: dict[str, str],
                 logdir: Path):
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
        self.wall_time = 0.0
        self.rss: dict[str, float | None] = {}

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
        procs = processes(a.layout, with_plant=not a.no_plant)
        executables = {p.name: resolve_executable(p) for p in procs}
        if a.log_dir:
            workdir = Path(a.log_dir)
            workdir.mkdir(parents=True, exist_ok=True)
        else:
            workdir = Path(tempfile.mkdtemp(prefix='mower-launch-'))
        lockstep = a.pacing == 'lockstep' and not a.no_plant
        params_file = workdir / 'parameters.yaml'
        overrides: dict[str, list[str]] = {}
        params_file.write_text(yaml.safe_dump(
            node_parameters(config, a.pacing, duration, recording=bool(a.record),
                            simulated=not a.no_plant, monitored=True, overrides=overrides),
            sort_keys=False))
        for change, names in overrides.items():
            print(f'mower-launch: {", ".join(names)}: {change}', file=sys.stderr)
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, self._on_signal)

        shm_before = fastdds_files()
        import rclpy
        from mower_sim.nodes.monitor import MONITOR_NAME, Monitor
        rclpy.init(args=[])
        node = rclpy.create_node(MONITOR_NAME, namespace='/' + a.namespace.strip('/')
                                 if a.namespace else None)
        bag = None
        if a.record:
            from mower_sim.bag import BagWriter
            bag = BagWriter(Path(a.record))
        plant = config.build('sim_plant')
        # Progress reports every half window: the plant never waits for one in steady state.
        monitor = Monitor(node, bag, a.namespace,
                          ack_every_ns=plant.period_ns * OBSERVER_WINDOW // 2 if lockstep else 0)
        from mower_msgs_py.nodes.node_main import make_executor, release
        executor = make_executor()
        executor.add_node(node)
        code = 0
        try:
            def start(proc):
                argv = [executables[proc.name]]
                if proc.composed and a.driver and not proc.plant and \
                        'left_motor_controller' in proc.nodes:
                    argv += ['--driver', a.driver]
                argv += process_arguments(proc, str(params_file), a.namespace)
                self.children.append(Child(proc, argv, env, workdir))
            for proc in procs:
                if not proc.plant:
                    start(proc)
            # One process per node: the plant last, once the monitor is matched to every
            # publisher it records, so the run starts with nothing of it lost. A composed
            # process holds the plant and publishers both; there the lockstep barrier (the
            # plant re-sends step 0 until the monitor holds it) does the same.
            if a.layout == 'processes':
                code = self.wait_matched(executor, monitor)
            if code == 0:
                for proc in procs:
                    if proc.plant:
                        start(proc)
                self._yield_cpu()
                code = self.watch(executor, monitor, duration, config)
                self.rss = {c.spec.name: peak_rss_mb(c.proc.pid) for c in self.children}
        finally:
            self.shutdown()
            release(executor)
            node.destroy_node()
            rclpy.try_shutdown()
            self.remove_stale_shm(shm_before)
        if code != 0:
            return code
        lost = monitor.states_lost(from_first=a.no_plant)   # a robot does not wait for it
        traces = monitor.arrays(relative=a.no_plant, release=True)    # the store is done
        if bag is not None:
            monitor.write_run_info(self.run_info(duration))
            bag.close()
            print(f'mower-launch: recorded {sum(bag.counts.values())} messages of '
                  f'{len(bag.counts)} topics in {a.record}', file=sys.stderr)
        completeness = observed_completeness(traces, plant.period_ns, plant.odom_every,
                                             duration if lockstep else None, lost)
        summary = summary_from_traces(a.scenario, a.profile, config, duration, traces)
        graph = {'pacing': a.pacing, 'layout': a.layout, 'composed': a.layout != 'processes',
                 'wall_time_s': self.wall_time, 'real_time_factor': monitor.stepping_rate(),
                 **completeness,
                 'unclean_stops': list(self.unclean),
                 'dev_shm_zombies_removed': len(self.zombies_removed),
                 'node_rss_MB': self.rss, 'launcher_rss_MB': peak_rss_mb(os.getpid()),
                 'observer_samples_dropped': {
                     name.rsplit('/', 1)[-1]: int(values.get('observer_samples_dropped', 0))
                     for name, (_, _, values) in monitor.status.items()}}
        problems = []
        # Samples the plant drops on purpose (fault injection) are never answered; in
        # realtime a few missed samples are stated, not fatal.
        dropping = config.build_settings('sim_plant').faults.drop_fraction > 0.0
        graph['samples_dropped_on_purpose'] = dropping
        missing = completeness['missing_motor_samples'] or \
            completeness['missing_tracking_samples']
        if missing and not dropping and \
                (lockstep or completeness['observed_fraction'] < REALTIME_MIN_OBSERVED):
            problems.append(f'the monitor misses {completeness["missing_motor_samples"]} of '
                            f'{completeness["expected_motor_samples"]} motor samples and '
                            f'{completeness["missing_tracking_samples"]} tracking samples: '
                            'the metrics rest on incomplete data')
        if a.pacing == 'realtime' and not a.no_plant:
            graph['realtime'] = realtime_figures(monitor)
            if graph['realtime'].get('keeping_up') != 'yes':
                problems.append('the realtime run did not keep up: '
                                f'{graph["realtime"].get("problem", "no plant diagnostics")}')
        graph['complete'] = not problems
        summary['graph'] = graph
        from mower_sim.report import summary_table, to_jsonable
        summary = to_jsonable(summary)
        print(summary_table(summary))
        if a.json:
            Path(a.json).write_text(json.dumps(summary, indent=2) + '\n')
        if a.traces:
            np.savez(a.traces, **traces)
        for problem in problems:
            print(f'mower-launch: error: {problem}', file=sys.stderr)
        return EXIT_INCOMPLETE if problems else 0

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

    def wait_matched(self, executor, monitor, timeout: float = 60.0) -> int:
        """Spin the monitor until it is matched to the controllers; 0, or an exit code."""
        deadline = time.monotonic() + timeout
        while not monitor.all_matched():
            executor.spin_once(timeout_sec=0.05)
            code = self.check_children()
            if code is not None:
                return code
            if self.stop_signal is not None:
                return 128 + self.stop_signal
            if time.monotonic() > deadline:
                missing = [t for t, n in monitor.matched.items() if n == 0]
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

    def watch(self, executor, monitor, duration: float, config: Config) -> int:
        import rclpy
        plant = config.build('sim_plant')
        steps = int(round(duration * 1e9 / plant.period_ns))
        steps -= steps % plant.odom_every
        last_motor_ns = (steps - 1) * plant.period_ns
        last_tick_ns = (steps - plant.odom_every) * plant.period_ns
        start = time.monotonic()
        shown = start
        a = self.args
        traces = monitor.traces
        checked = start
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.05)
            now = time.monotonic()
            if self.stop_signal is not None:
                print(f'mower-launch: signal {self.stop_signal}, stopping', file=sys.stderr)
                self.wall_time = now - start
                return 128 + self.stop_signal
            if now - checked >= CHILD_POLL_S:
                checked = now
                code = self.check_children()
                if code is not None:
                    self.wall_time = now - start
                    return code
            if a.pacing == 'lockstep' and not a.no_plant:
                done = (all(_reached(s.last_stamp, last_motor_ns) for s in traces.motor.values())
                        and _reached(traces.tracking.last_stamp, last_tick_ns))
            else:
                # Realtime: ``duration`` of wall time from the first sample observed (the
                # plant starts once it has discovered the graph, which takes a few seconds).
                first = monitor.first[0] if monitor.first else None
                done = monitor.mission_complete or (first is not None and
                                                    now - first >= duration)
                if first is None and now - start > REALTIME_START_TIMEOUT_S:
                    print(f'mower-launch: no controller state within '
                          f'{REALTIME_START_TIMEOUT_S:.0f} s', file=sys.stderr)
                    self.wall_time = now - start
                    return EXIT_NODE_DIED
            if done:
                self.wall_time = now - start
                self._progress(self._run_time(monitor), duration, now - start, final=True)
                return 0
            if a.progress and now - shown >= 2.0:
                shown = now
                self._progress(self._run_time(monitor), duration, now - start)
        self.wall_time = time.monotonic() - start
        return 0

    def _run_time(self, monitor) -> float:
        """Seconds of the run observed: sim time, or on a robot from the first sample."""
        if self.args.no_plant and monitor.first is not None:
            return monitor.latest_time() - monitor.first[1] * 1e-9
        return monitor.latest_time()

    @staticmethod
    def _progress(sim: float, duration: float, wall: float, final: bool = False) -> None:
        rate = sim / wall if wall > 0 else 0.0
        sys.stderr.write(f'\rgraph: {sim:8.2f} / {duration:.2f} s of the run, {rate:5.2f}x '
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
                   help='simulated seconds (lockstep) or wall seconds from the first sample '
                        '(realtime); default: the scenario\'s, or the whole path')
    p.add_argument('--no-plant', action='store_true',
                   help='start everything but sim_plant (a hardware driver provides it)')
    p.add_argument('--layout', choices=LAYOUTS, default=None,
                   help='processes: one per node; wheels: the plant (or driver) and both '
                        'motor controllers in one process, the others in their own; all: '
                        'every node in one process (default: all)')
    p.add_argument('--compose', nargs='?', const='all', choices=('all', 'wheels'),
                   default=None, help='short for --layout all (or --compose wheels)')
    p.add_argument('--driver', metavar='MODULE:CLASS', default='',
                   help='with --no-plant and --layout wheels: a hardware driver node class '
                        'hosted in the wheel loop process in the plant\'s place')
    p.add_argument('--json', metavar='OUT', help='write the metrics as JSON')
    p.add_argument('--traces', metavar='OUT.npz', help='write the observed traces')
    p.add_argument('--record', metavar='DIR',
                   help='write a rosbag2 bag (MCAP) of every topic into DIR (must not exist)')
    p.add_argument('--log-dir', metavar='DIR',
                   help='keep the parameter file and each node\'s log here')
    p.add_argument('--no-progress', dest='progress', action='store_false',
                   help='no progress line on stderr')
    return p


# Simulation's fastest layout; on a robot --layout wheels (README, "Layouts").
DEFAULT_LAYOUT = 'all'


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.layout and args.compose and args.layout != args.compose:
        parser.error(f'--layout {args.layout} and --compose {args.compose} disagree')
    args.layout = args.layout or args.compose or DEFAULT_LAYOUT
    if args.driver and not (args.no_plant and args.layout == 'wheels'):
        parser.error('--driver needs --no-plant and --layout wheels')
    try:
        return Launch(args).run()
    except MowerError as err:
        print(f'mower-launch: error: {err}', file=sys.stderr)
        return EXIT_BAD_CONFIG


if __name__ == '__main__':
    sys.exit(main())
