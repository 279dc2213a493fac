"""``mower-launch``: run the node graph, watch it on its topics, report like ``mower-sim``.

This module starts, watches and stops a run; each job around it has its own module:
``command_line`` (the options and the checks made before anything starts),
``mower_sim.config.layouts`` (which nodes, in which processes of a layout),
``mower_sim.config.graph_parameters`` (their one parameter file), ``processes`` (starting and
stopping them), ``mower_sim.nodes.monitor`` (the monitor node), ``run_report`` (the table,
JSON and figures at the end) and ``mower_sim.reports.run_metrics`` (the graph's figures).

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
import os
import signal
import sys
import time
from pathlib import Path
from typing import Any

import yaml

from mower_control.errors import MowerError, ParameterError
from mower_msgs_py.errors import EXIT_BAD_INPUT
from mower_sim.config.files import Config, load_config
from mower_sim.config.layouts import DEFAULT_LAYOUT, EXCITER, ProcessSpec, processes
from mower_sim.config.graph_parameters import (GraphPlan, calibration_plan, graph_plan,
                                               with_estimator)
from mower_sim.graph.command_line import (ProgressStream, build_parser, command_line_problem,
                                          run_log_dir)
from mower_sim.graph.processes import Child, ament_prefixes, peak_rss_mb, resolve_executable
from mower_sim.graph.run_report import (CALIBRATION_WALL_FACTOR, EXIT_INCOMPLETE,
                                        STREAM_CHUNK_NS, RunFacts, StreamScore,
                                        report_calibration, report_run, run_time)
from mower_sim.graph.shm import fastdds_files, remove_zombies
from mower_sim.plant.lockstep import OBSERVER_WINDOW

__all__ = ['EXIT_BAD_INPUT', 'EXIT_INCOMPLETE', 'EXIT_NODE_DIED', 'STREAM_CHUNK_NS', 'Launch',
           'build_parser', 'main']

EXIT_NODE_DIED = 1
CHILD_POLL_S = 0.05               # how often the monitor loop asks whether a node died
REALTIME_WALL_FACTOR = 3.0       # a simulated run whose sim time slipped by two thirds
REALTIME_START_TIMEOUT_S = 90.0   # the plant's start_timeout (30 s) on a slow machine, and more
STOP_GRACE_S = 10.0


def _reached(stamp: int | None, bound: int) -> bool:
    return stamp is not None and stamp >= bound


class _Stopped(Exception):
    """The run ends (a node died, a stop signal) while the managed nodes are brought up."""

    def __init__(self, code: int) -> None:
        super().__init__(code)
        self.code = code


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
        self.stream: StreamScore | None = None
        self.live: Any = None           # --live: mower_sim.graph.live_view.LiveView
        self.live_counts: dict[str, int] | None = None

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
            if self.stream is not None:
                self.stream.discard()
            return code
        if self.calibrating:
            return report_calibration(a, monitor, bag, duration)
        facts = RunFacts(self.wall_time, self.unclean, self.zombies_removed, self.rss,
                         self.live_counts)
        return report_run(a, config, monitor, bag, duration, facts, self.stream)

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
        from rclpy.signals import SignalHandlerOptions
        # The launcher's own SIGINT/SIGTERM handler (run) stops the run and its nodes in
        # order; rclpy's would shut the monitor's context down under it.
        rclpy.init(args=[], signal_handler_options=SignalHandlerOptions.NO)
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
        # Realtime: the plant's clock waits until the control path of these nodes is wired,
        # and the managed ones are active (bring_up).
        monitor.wired_nodes = frozenset(n for proc, _ in plan.processes for n in proc.nodes)
        monitor.hold_ready = bool(plan.managed)
        if a.stream:
            self.stream = StreamScore(config, monitor, a)
        if a.live is not None:
            self.start_live(monitor, plant.track_width)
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
            # The managed nodes alone in their processes are configured in order; once the
            # driver is up they are activated in the same order (bring_up).
            code = self.bring_up(executor, node, plan.managed, 'configure')
            # One process per node: the plant last, once the monitor is matched to every
            # publisher it records, so the run starts with nothing of it lost. A composed
            # process holds the plant and publishers both; there the lockstep barrier (the
            # plant re-sends step 0 until the monitor holds it) does the same.
            if code == 0 and a.layout == 'processes' and not self.calibrating:
                code = self.wait_matched(executor, monitor)
            if code == 0:
                for proc in procs:
                    if proc.plant:
                        start(proc)
                code = self.bring_up(executor, node, plan.managed, 'activate')
                monitor.hold_ready = False
            if code == 0:
                self._yield_cpu()
                code = self.watch(executor, monitor, duration, config)
                self.rss = {c.spec.name: peak_rss_mb(c.proc.pid) for c in self.children}
        finally:
            if self.live is not None:
                self.live_counts = self.live.close()
            self.shutdown()
            release(executor)
            node.destroy_node()
            rclpy.try_shutdown()
            self.remove_stale_shm(shm_before)
        return code, monitor, bag

    def start_live(self, monitor: Any, track_width: float) -> None:
        """``--live``: the Foxglove server, fed by the monitor (before any node starts, so a
        client can connect while the graph is discovered)."""
        a = self.args
        try:
            from mower_sim.graph.live_view import LAYOUT_FILE, LiveView
        except ImportError as err:
            raise ParameterError(f'--live needs the Foxglove SDK (pip install foxglove-sdk): '
                                 f'{err}') from None
        try:
            self.live = LiveView(a.live, a.live_host, track_width=track_width)
        except RuntimeError as err:       # the SDK's: the port is taken, the host unknown
            raise ParameterError(f'--live {a.live}: cannot serve on {a.live_host}: {err}') \
                from None
        monitor.attach_live(self.live)
        print(f'mower-launch: live view on ws://{a.live_host}:{self.live.port} (Foxglove: '
              f'Open connection, Foxglove WebSocket; layout {LAYOUT_FILE})', file=sys.stderr,
              flush=True)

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

    def bring_up(self, executor: Any, node: Any, names: tuple[str, ...],
                 transition: str) -> int:
        """``transition`` (configure, activate) for each managed node of ``names`` in order,
        through its ``~/change_state`` (``mower_control.nodes.lifecycle_manager``); before
        activating, wait for the driver's encoders. 0, or the exit code: 2 naming a node
        that failed its transition (with its last log lines), 1 if a node died."""
        from mower_control.nodes.lifecycle_manager import (TransitionFailed, change_state,
                                                           wait_for_driver)
        from mower_msgs_py import topics
        if not names:
            return 0

        def spin() -> None:
            executor.spin_once(timeout_sec=0.05)
            code = self.check_children()
            if code is None and self.stop_signal is not None:
                code = 128 + self.stop_signal
            if code is not None:
                raise _Stopped(code)
        try:
            if transition == 'activate':
                wait_for_driver(node, topics.JOINT_STATES, spin)
            change_state(node, list(names), transition, spin)
        except _Stopped as stop:
            return stop.code
        except TransitionFailed as err:
            name = str(err).split(':', 1)[0]
            logs = {c.spec.name: c for c in self.children}
            tail = f'; its last log lines:\n{logs[name].tail()}' if name in logs else ''
            print(f'mower-launch: node {err}{tail}', file=sys.stderr)
            return EXIT_BAD_INPUT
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
                self._progress(run_time(monitor, a.no_plant), duration, now - start,
                               final=True)
                return 0
            if a.progress and now - shown >= 2.0:
                shown = now
                self._progress(run_time(monitor, a.no_plant), duration, now - start)
        self.wall_time = time.monotonic() - start
        return 0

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
        from mower_sim.nodes.mower_graph import driver_problem     # imports the nodes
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
