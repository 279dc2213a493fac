"""``mower-launch``: run the node graph, watch it on its topics, report like ``mower-sim``.

This module is the command and its run; each job around it has its own module:
``mower_sim.config.layouts`` (which nodes, in which processes of a layout),
``mower_sim.config.graph_parameters`` (their one parameter file), ``processes`` (starting and
stopping them), ``mower_sim.nodes.monitor`` (the monitor node) and
``mower_sim.reports.run_metrics`` (what a run reports).

Each process of the layout is resolved through the ament index (what ``ros2 run`` does) and
started with ``--ros-args --params-file``. The parameter file is the
merge of profile, scenario, ``--params`` files and ``--set`` overrides, validated before any
node starts. The launcher's own monitor node records the controllers' state and the tracking
error from the topics and computes the same metrics and JSON keys as ``mower-sim``.

The run ends when the plant reached the scenario's duration (lockstep; realtime too, within
three times the duration of wall time when a busy machine slips sim time), when the wall-clock
duration is over (realtime without a plant), when the mission is complete (a calibration run
waits for it, as its sequence runs on the driver's stamps), or when a node dies
(exit code 1, naming the node and showing its last log lines). SIGINT and SIGTERM are
forwarded to every node.
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
import signal
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from mower_control.errors import MowerError, ParameterError
from mower_msgs_py.errors import EXIT_BAD_INPUT
from mower_sim.command import Parser
from mower_sim.config.files import Config, add_config_arguments, load_config, scenario_help
from mower_sim.config.layouts import (DEFAULT_LAYOUT, EXCITER, LAYOUTS, ProcessSpec,
                                      namespace_problem, processes)
from mower_sim.config.graph_parameters import (GraphPlan, calibration_plan, graph_plan,
                                               with_estimator)
from mower_sim.plant.lockstep import OBSERVER_WINDOW
from mower_sim.graph.processes import Child, ament_prefixes, peak_rss_mb, resolve_executable
from mower_sim.reports.run_metrics import (REALTIME_MIN_ANSWERED, REALTIME_MIN_OBSERVED,
                                           estimator_figures, observed_completeness,
                                           realtime_figures, summary_from_traces)
from mower_sim.graph.shm import fastdds_files, remove_zombies
from mower_sim.reports.outputs import output_file

EXIT_NODE_DIED = 1
EXIT_INCOMPLETE = 3     # the run could not keep up, or its metrics rest on incomplete data
CHILD_POLL_S = 0.05               # how often the monitor loop asks whether a node died
CALIBRATION_WALL_FACTOR = 10.0   # a driver whose clock runs at a tenth of the wall clock
REALTIME_WALL_FACTOR = 3.0       # a simulated run whose sim time slipped by two thirds
REALTIME_START_TIMEOUT_S = 90.0   # the plant's start_timeout (30 s) on a slow machine, and more
STOP_GRACE_S = 10.0
# ROS 2 domain ids that Fast DDS maps to ports on every platform (0 ... 232).
MAX_DOMAIN_ID = 232


def _reached(stamp: int | None, bound: int) -> bool:
    return stamp is not None and stamp >= bound


# -- the run ---------------------------------------------------------------------------------
class Launch:
    """Start, watch and stop one run of the graph."""

    def __init__(self, args: argparse.Namespace) -> None:
        self.args = args
        self.repo = Path(__file__).resolve().parents[4]
        self.children: list[Child] = []
        self.unclean: list[str] = []    # nodes that did not stop cleanly (see Child.wait)
        self.zombies_removed: list[str] = []
        self.stop_signal: int | None = None
        self.wall_time = 0.0
        self.rss: dict[str, float | None] = {}
        self.calibrating = False        # the calibrate scenario: motor_exciter alone

    def environment(self) -> dict[str, str]:
        env = dict(os.environ)
        if self.args.domain_id is not None:
            env['ROS_DOMAIN_ID'] = str(self.args.domain_id)
        env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
        env['AMENT_PREFIX_PATH'] = os.pathsep.join(ament_prefixes(self.repo))
        env.setdefault('PYTHONUNBUFFERED', '1')
        env.setdefault('RCUTILS_LOGGING_BUFFERED_STREAM', '0')
        return env

    def _on_signal(self, signum: int, frame: Any) -> None:
        self.stop_signal = signum

    def run(self) -> int:
        a = self.args
        config = load_config(a.scenario, a.profile, a.params, a.set)
        from mower_sim.offline.scenarios import tracking_duration
        kind = config.build('mower_sim').kind
        if kind == 'motor':
            raise ParameterError(f'scenario {a.scenario!r} is a speed-loop scenario; the node '
                                 'graph runs the tracking scenarios (circle, detour, lawn, '
                                 'lawn_hectare, plan) and calibrate')
        self.calibrating = kind == 'calibrate'
        if self.calibrating and not a.no_plant:
            raise ParameterError(f'scenario {a.scenario!r} drives the motors open loop, for a '
                                 'lifted robot: run it with --no-plant, against the robot or '
                                 'the hardware emulator')
        if self.calibrating:
            # The sequence, and a second of 0 V after it for the recorder.
            duration = a.duration or config.build(EXCITER.name).duration + 1.0
        else:
            duration = a.duration if a.duration else tracking_duration(config)
        env = self.environment()
        os.environ.update({k: env[k] for k in ('ROS_DOMAIN_ID', 'AMENT_PREFIX_PATH',
                                               'ROS_AUTOMATIC_DISCOVERY_RANGE') if k in env})
        procs = ([EXCITER] if self.calibrating
                 else processes(a.layout, not a.no_plant, with_estimator(config, not a.no_plant)))
        executables = {p.name: resolve_executable(p) for p in procs}
        if a.log_dir:
            workdir = Path(a.log_dir)
            workdir.mkdir(parents=True, exist_ok=True)
        else:
            workdir = run_log_dir()
        plan = self.write_parameters(config, workdir / 'parameters.yaml', duration)
        a.pacing = plan.pacing          # realtime without the plant (graph_plan decides)
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, self._on_signal)
        code, monitor, bag = self.run_graph(config, plan, executables, env, workdir, duration)
        if not a.log_dir:
            print(f'mower-launch: the node logs are kept in {workdir}', file=sys.stderr)
        if code != 0:
            trace_file = getattr(self, 'trace_file', None)
            if trace_file is not None:
                trace_file.discard()               # nothing half-written left behind
            return code
        return self.report(config, monitor, bag, duration)

    @property
    def lockstep(self) -> bool:
        return self.args.pacing == 'lockstep'     # never without the plant (graph_plan)

    def write_parameters(self, config: Config, path: Path, duration: float) -> GraphPlan:
        """The graph's plan and its parameter file at ``path``; say which file values the
        pacing overrides."""
        a = self.args
        overrides: dict[str, list[str]] = {}
        if self.calibrating:
            plan = calibration_plan(config, a.namespace, str(path), recording=bool(a.record))
            path.write_text(yaml.safe_dump(plan.parameters, sort_keys=False))
            return plan
        plan = graph_plan(config, a.pacing, not a.no_plant, a.namespace, a.layout, str(path),
                          duration, recording=bool(a.record), monitored=True,
                          overrides=overrides)
        path.write_text(yaml.safe_dump(plan.parameters, sort_keys=False))
        for change, names in overrides.items():
            print(f'mower-launch: {", ".join(names)}: {change}', file=sys.stderr)
        return plan

    def run_graph(self, config: Config, plan: GraphPlan, executables: dict[str, str],
                  env: dict[str, str], workdir: Path, duration: float) -> tuple[int, Any, Any]:
        """Start the monitor and the node processes, watch the run, stop everything.

        Returns ``(exit code, monitor, bag writer or None)``.
        """
        a = self.args
        lockstep = self.lockstep
        shm_before = fastdds_files()
        import rclpy
        from mower_sim.nodes.monitor import MONITOR_NAME, Monitor
        rclpy.init(args=[])
        node = rclpy.create_node(MONITOR_NAME, namespace='/' + a.namespace.strip('/')
                                 if a.namespace else None)
        bag = None
        if a.record:
            from mower_sim.records.bag import BagWriter
            bag = BagWriter(Path(a.record))
        plant = config.build('sim_plant')
        # Progress reports every half window: the plant never waits for one in steady state.
        monitor = Monitor(node, bag, a.namespace,
                          ack_every_ns=plant.period_ns * OBSERVER_WINDOW // 2 if lockstep else 0)
        # Realtime: the plant's clock waits until the control path of these nodes is wired.
        monitor.wired_nodes = frozenset(n for proc, _ in plan.processes for n in proc.nodes)
        if a.stream:
            self.start_stream(config, monitor)
        from mower_msgs_py.nodes.node_main import make_executor, release
        executor = make_executor()
        executor.add_node(node)
        code = 0
        try:
            arguments = {proc.name: args for proc, args in plan.processes}
            procs = [proc for proc, _ in plan.processes]

            def start(proc: ProcessSpec) -> None:
                argv = [executables[proc.name]]
                if proc.composed and a.driver and not proc.plant and \
                        'left_motor_controller' in proc.nodes:
                    argv += ['--driver', a.driver]
                argv += arguments[proc.name]
                self.children.append(Child(proc, argv, env, workdir))
            for proc in procs:
                if not proc.plant:
                    start(proc)
            # One process per node: the plant last, once the monitor is matched to every
            # publisher it records, so the run starts with nothing of it lost. A composed
            # process holds the plant and publishers both; there the lockstep barrier (the
            # plant re-sends step 0 until the monitor holds it) does the same.
            if a.layout == 'processes' and not self.calibrating:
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
        return code, monitor, bag

    def report(self, config: Config, monitor: Any, bag: Any, duration: float) -> int:
        """Print the table (and write the JSON, traces, bag) from what the monitor holds;
        exit 3 if the run could not keep up or its figures rest on incomplete data."""
        a = self.args
        if self.calibrating:
            return self.report_calibration(monitor, bag, duration)
        lockstep = self.lockstep
        plant = config.build('sim_plant')
        lost = monitor.states_lost(from_first=a.no_plant)   # a robot does not wait for it
        if a.stream:
            monitor.finish_stream()
            traces: dict[str, np.ndarray] = {}
            held = monitor.streamed['motor'], monitor.streamed['tracking']
        else:
            traces = monitor.arrays(relative=a.no_plant, release=True)   # the store is done
            held = len(traces['t']), len(traces['t_kin'])
        if bag is not None:
            monitor.write_run_info(self.run_info(duration))
            bag.close()
            print(f'mower-launch: recorded {sum(bag.counts.values())} messages of '
                  f'{len(bag.counts)} topics in {a.record}', file=sys.stderr)
        completeness = observed_completeness(*held, plant.period_ns, plant.odom_every,
                                             duration if lockstep else None, lost,
                                             monitor.encoder_samples())
        try:
            summary = self.streamed_summary(config, duration, held) if a.stream else \
                summary_from_traces(a.scenario, a.profile, config, duration, traces)
        except MowerError as err:
            print(f'mower-launch: error: {err}', file=sys.stderr)
            return EXIT_INCOMPLETE
        graph = {'pacing': a.pacing, 'layout': a.layout, 'composed': a.layout != 'processes',
                 'wall_time_s': self.wall_time, 'real_time_factor': monitor.stepping_rate(),
                 **completeness,
                 'unclean_stops': list(self.unclean),
                 'dev_shm_zombies_removed': len(self.zombies_removed),
                 'node_rss_MB': self.rss, 'launcher_rss_MB': peak_rss_mb(os.getpid()),
                 **({'monitor_rows_held_max': monitor.held_max} if a.stream else {}),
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
        if a.no_plant and completeness['answered_fraction'] < REALTIME_MIN_ANSWERED:
            # Stated, not failed: a controller that falls behind answers the newest sample by
            # design (topics.NEWEST_SENSOR); the tracking figures say whether that mattered.
            published = completeness['expected_motor_samples']
            unanswered = completeness['unanswered_motor_samples']
            print(f'mower-launch: note: the controllers answered {published - unanswered} of '
                  f'the {published} encoder samples the driver published ({unanswered} '
                  f'unanswered, {1 - completeness["answered_fraction"]:.0%}): each answered '
                  'the newest when it fell behind', file=sys.stderr)
        estimator = estimator_figures(monitor)
        if estimator is not None:
            graph['estimator'] = estimator
        if a.pacing == 'realtime' and not a.no_plant:
            graph['realtime'] = realtime_figures(monitor)
            rt = graph['realtime']
            if 'slip_note' in rt:
                print(f'mower-launch: note: sim time slipped {rt.get("sim_time_slip_s", 0.0):.2f} '
                      f's, {rt.get("slip_fraction", 0.0):.1%} of the wall time'
                      f'{rt["slip_note"][len("sim time slipped"):]}', file=sys.stderr)
            if graph['realtime'].get('keeping_up') != 'yes':
                problems.append('the realtime run did not keep up: '
                                f'{graph["realtime"].get("problem", "no plant diagnostics")}')
        graph['complete'] = not problems
        summary['graph'] = graph
        from mower_sim.reports.scenario_report import print_summary
        print_summary(summary, a.json)
        if a.traces and not a.stream:
            np.savez(a.traces, **traces)     # type: ignore[arg-type]
        if a.plot and not a.stream and len(traces['t']) and len(traces['t_kin']):
            from mower_sim.reports.report_bag import plot_observed
            plot_observed(traces, config, Path(a.plot),
                          f'{a.scenario} ({a.profile}), mower-launch --layout {a.layout}')
        for problem in problems:
            print(f'mower-launch: error: {problem}', file=sys.stderr)
        return EXIT_INCOMPLETE if problems else 0

    def start_stream(self, config: Config, monitor: Any) -> None:
        """``--stream``: the monitor scores chunk by chunk, as ``mower-sim run --stream``
        does (``scenarios.stream_score``), and writes ``--traces`` as it goes."""
        from mower_sim.offline.scenarios import stream_score
        from mower_sim.offline.streaming import observed_chunk
        from mower_sim.records.traces import TraceFile
        self.score = stream_score(config)
        self.trace_file = TraceFile(self.args.traces) if self.args.traces else None

        def sink(chunk: dict[str, np.ndarray]) -> None:
            self.score(*observed_chunk(chunk))
            if self.trace_file is not None:
                self.trace_file.add(chunk)
        monitor.stream(sink, STREAM_CHUNK_NS, relative=self.args.no_plant)

    def streamed_summary(self, config: Config, duration: float,
                         held: tuple[int, int]) -> dict[str, Any]:
        """The summary of a streamed run (the same metrics as ``mower-sim run --stream``)."""
        from mower_sim.offline.scenarios import scenario_path, streamed_summary
        if self.trace_file is not None:
            self.trace_file.close()
        for count, what in zip(held, ('controller_state', 'tracking_error')):
            if not count:
                raise MowerError(f'no {what} sample was observed: nothing to score')
        trajectory = config.build('trajectory_publisher')
        path = None if trajectory.path == 'path' and not trajectory.plan.file else \
            scenario_path(config)
        return streamed_summary(self.args.scenario, self.args.profile, duration, path,
                                self.score)

    def report_calibration(self, monitor: Any, bag: Any, duration: float) -> int:
        """A calibration run has no tracking metrics: say what was recorded, and what next."""
        a = self.args
        traces = monitor.arrays(relative=True, release=True)
        answered = len(traces['t'])
        if bag is not None:
            monitor.write_run_info(self.run_info(duration))
            bag.close()
            print(f'mower-launch: recorded {sum(bag.counts.values())} messages of '
                  f'{len(bag.counts)} topics in {a.record}; identify the motors with '
                  f'mower-calibrate {a.record}', file=sys.stderr)
        else:
            print('mower-launch: calibration run without --record: nothing to identify from',
                  file=sys.stderr)
        print(f'calibration: {answered} encoder samples answered, complete: '
              f'{"yes" if monitor.mission_complete else "no"}')
        if not monitor.mission_complete:
            print(f'mower-launch: error: the excitation sequence was not over after '
                  f'{CALIBRATION_WALL_FACTOR:g} times its duration of wall time: the driver '
                  f'published {self._run_time(monitor):.2f} s of encoder samples',
                  file=sys.stderr)
        return 0 if monitor.mission_complete else EXIT_INCOMPLETE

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

    def wait_matched(self, executor: Any, monitor: Any, timeout: float = 60.0) -> int:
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
                refused = child.proc.returncode == EXIT_BAD_INPUT
                return EXIT_BAD_INPUT if refused else EXIT_NODE_DIED
        return None

    def watch(self, executor: Any, monitor: Any, duration: float, config: Config) -> int:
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
            if self.lockstep:
                done = (all(_reached(s.last_stamp, last_motor_ns) for s in traces.motor.values())
                        and _reached(traces.tracking.last_stamp, last_tick_ns))
            else:
                # Realtime: a robot (no plant) runs ``duration`` of wall time from the first
                # sample observed (the graph's start waits for discovery, a few seconds). The
                # simulated plant runs until its ``duration`` of simulated time was observed:
                # a busy machine slips sim time (the plant pauses rather than jump), so that
                # may take longer, up to REALTIME_WALL_FACTOR times the duration of wall time.
                # A calibration's sequence runs on the driver's sample stamps, so it lasts as
                # long as the driver takes to publish them: wait for its end, up to
                # CALIBRATION_WALL_FACTOR times the sequence's duration.
                first = monitor.first[0] if monitor.first else None
                simulated = not a.no_plant and not self.calibrating
                wall = duration * (CALIBRATION_WALL_FACTOR if self.calibrating else
                                   REALTIME_WALL_FACTOR if simulated else 1.0)
                done = monitor.mission_complete or (first is not None and now - first >= wall)
                if simulated and _reached(traces.tracking.last_stamp, last_tick_ns):
                    done = True                   # the last kinematic tick was observed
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

    def _run_time(self, monitor: Any) -> float:
        """Seconds of the run observed: sim time, or on a robot from the first sample."""
        if self.args.no_plant and monitor.first is not None:
            return monitor.latest_time() - monitor.first[1] * 1e-9
        return monitor.latest_time()

    @staticmethod
    def _progress(sim: float, duration: float, wall: float, final: bool = False) -> None:
        """The progress line, rewritten in place (``ProgressStream`` ends it before any
        other text)."""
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
    p = Parser(prog='mower-launch', description=__doc__.split('\n\n')[0])
    p.add_argument('--scenario', default='detour', help=scenario_help('detour'))
    add_config_arguments(p)
    p.add_argument('--namespace', default='', help='namespace of every node and topic')
    p.add_argument('--domain-id', type=int, default=None, help='ROS_DOMAIN_ID of the run')
    p.add_argument('--pacing', choices=('lockstep', 'realtime'), default='lockstep',
                   help='lockstep: the plant steps once every node answered (deterministic, equal '
                        'to mower-sim); realtime: the wall clock paces the plant (default: '
                        'lockstep; realtime with --no-plant)')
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
    p.add_argument('--json', type=output_file, metavar='OUT', help='write the metrics as JSON')
    p.add_argument('--traces', type=output_file, metavar='OUT.npz',
                   help='write the observed traces')
    p.add_argument('--plot', type=output_file, metavar='OUT.png',
                   help="the figure of the run, as mower-sim run --plot draws it, from what the "
                        "monitor observed")
    p.add_argument('--record', metavar='DIR',
                   help='write a rosbag2 bag (MCAP) of every topic into DIR (must not exist)')
    p.add_argument('--log-dir', metavar='DIR',
                   help='keep the parameter file and each node\'s log here (default: a '
                        f'folder of the run\'s own under ROS_LOG_DIR or ~/.ros/log, the '
                        f'newest {KEEP_RUNS} runs kept)')
    p.add_argument('--stream', action='store_true',
                   help='score chunk by chunk and write --traces as the run goes, as mower-sim '
                        'run --stream does: the memory of a chunk for a mission of hours (the '
                        'same metrics; no figure, no steady-state jitter)')
    p.add_argument('--no-progress', dest='progress', action='store_false',
                   help='no progress line on stderr')
    return p


# --stream: the monitor hands on its traces in chunks of this much of the run [ns].
STREAM_CHUNK_NS = 10_000_000_000

# Runs whose node logs are kept in the log folder (the newest; older ones are removed).
KEEP_RUNS = 20


def log_root() -> Path:
    """Where ROS 2 keeps logs: ``ROS_LOG_DIR``, else ``ROS_HOME/log``, else ``~/.ros/log``."""
    if os.environ.get('ROS_LOG_DIR'):
        return Path(os.environ['ROS_LOG_DIR']).expanduser()
    home = os.environ.get('ROS_HOME') or str(Path.home() / '.ros')
    return Path(home).expanduser() / 'log'


def run_log_dir() -> Path:
    """A new folder for this run's parameter file and node logs under ``log_root()``,
    named by its start time and process id; the oldest beyond ``KEEP_RUNS`` are removed."""
    root = log_root()
    root.mkdir(parents=True, exist_ok=True)
    prune_runs(root, KEEP_RUNS - 1)
    stamp = time.strftime('%Y-%m-%d-%H-%M-%S')
    return Path(tempfile.mkdtemp(prefix=f'mower-launch-{stamp}-{os.getpid()}-', dir=root))


def prune_runs(root: Path, keep: int) -> list[Path]:
    """Remove the oldest ``mower-launch-*`` run folders in ``root`` beyond the newest
    ``keep``, except those of a launcher still running (its pid is in the name); return the
    removed ones."""
    runs = sorted((p for p in root.glob('mower-launch-*') if p.is_dir()),
                  key=lambda p: p.stat().st_mtime)
    removed = []
    for old in runs[:max(len(runs) - keep, 0)]:
        parts = old.name.split('-')
        pid = int(parts[8]) if len(parts) > 8 and parts[8].isdigit() else 0
        if pid and pid != os.getpid() and Path(f'/proc/{pid}').exists():
            continue                      # another launcher's run, still going
        shutil.rmtree(old, ignore_errors=True)
        removed.append(old)
    return removed


def driver_problem(path: str) -> str | None:
    """Why ``--driver MODULE:CLASS`` cannot be hosted, found before anything starts: the
    module does not import, the class is missing, or it is no rclpy node."""
    from rclpy.node import Node
    from mower_sim.nodes.mower_graph import load_class
    try:
        cls = load_class(path)
    except ValueError as err:
        return str(err)
    except Exception as err:      # noqa: B902 - the user's module failed while importing
        return f'--driver {path!r}: importing it raised {type(err).__name__}: {err}'
    if not (isinstance(cls, type) and issubclass(cls, Node)):
        return f'--driver {path!r}: {cls!r} is not a rclpy.node.Node subclass'
    return None


def command_line_problem(args: argparse.Namespace) -> str | None:
    """What is wrong with the options that no parameter file decides, before anything
    starts; None if nothing."""
    if not math.isfinite(args.duration) or args.duration < 0.0:
        return f'--duration {args.duration}: must be >= 0 s (0: the whole scenario)'
    if args.stream and args.plot:
        return '--stream keeps no traces to plot: leave out --plot (or plot --traces later)'
    ns = namespace_problem(args.namespace)
    if ns:
        return f'--namespace {args.namespace!r}: {ns}'
    if args.domain_id is not None and not 0 <= args.domain_id <= MAX_DOMAIN_ID:
        return f'--domain-id {args.domain_id}: must be 0 ... {MAX_DOMAIN_ID}'
    if args.record and Path(args.record).exists():
        return f'--record {args.record}: exists already (a bag is written into a new folder)'
    if args.record and not Path(args.record).absolute().parent.is_dir():
        return f'--record {args.record}: its parent folder does not exist'
    # --json, --traces and --plot were checked as they were read (outputs.output_file).
    if args.log_dir and Path(args.log_dir).exists() and not Path(args.log_dir).is_dir():
        return f'--log-dir {args.log_dir}: is a file'
    return None


class ProgressStream:
    """``sys.stderr`` while a progress line may be open: text that is not the progress line
    itself (an error, a warning, a traceback) starts on a line of its own."""

    def __init__(self, stream: Any) -> None:
        self.stream = stream
        self.open = False           # a progress line was written and not ended

    def write(self, text: str) -> int:
        if self.open and text and not text.startswith('\r'):
            self.stream.write('\n')
        if text:
            self.open = text.startswith('\r') and not text.endswith('\n')
        return self.stream.write(text)

    def __getattr__(self, name: str) -> Any:
        return getattr(self.stream, name)


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.progress and not isinstance(sys.stderr, ProgressStream):
        sys.stderr = ProgressStream(sys.stderr)
    if args.layout and args.compose and args.layout != args.compose:
        parser.error(f'--layout {args.layout} and --compose {args.compose} disagree')
    args.layout = args.layout or args.compose or DEFAULT_LAYOUT
    if args.driver and not (args.no_plant and args.layout == 'wheels'):
        parser.error('--driver needs --no-plant and --layout wheels')
    if args.driver:
        problem = driver_problem(args.driver)
        if problem:
            parser.error(problem)
    problem = command_line_problem(args)
    if problem:
        parser.error(problem)
    try:
        return Launch(args).run()
    except MowerError as err:
        print(f'mower-launch: error: {err}', file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == '__main__':
    sys.exit(main())
