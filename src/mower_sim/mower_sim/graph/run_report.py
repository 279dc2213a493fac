"""What ``mower-launch`` reports when a run is over: the metrics table and JSON of what the
monitor observed (as ``mower-sim`` reports an offline run), with the graph's own figures (how
complete the observation was, realtime keeping up, the nodes' memory), or a calibration run's
record; and ``--stream``, scoring chunk by chunk as the run goes.

Exit code 3 (``EXIT_INCOMPLETE``) says that the run could not keep up or that its metrics rest
on incomplete data.
"""

from __future__ import annotations

import argparse
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mower_control.errors import MowerError
from mower_sim.config.files import Config
from mower_sim.graph.processes import peak_rss_mb
from mower_sim.reports.run_metrics import (REALTIME_MIN_ANSWERED, REALTIME_MIN_OBSERVED,
                                           estimator_figures, observed_completeness,
                                           realtime_figures, summary_from_traces)

EXIT_INCOMPLETE = 3     # the run could not keep up, or its metrics rest on incomplete data
CALIBRATION_WALL_FACTOR = 10.0   # a driver whose clock runs at a tenth of the wall clock
# --stream: the monitor hands on its traces in chunks of this much of the run [ns].
STREAM_CHUNK_NS = 10_000_000_000


@dataclass
class RunFacts:
    """What the launcher knows of a run besides what its monitor observed."""

    wall_time: float = 0.0                                    # [s] from start to stop
    unclean: list[str] = field(default_factory=list)          # nodes that had to be killed
    zombies_removed: list[str] = field(default_factory=list)  # /dev/shm files removed
    rss: dict[str, float | None] = field(default_factory=dict)   # [MB] peak, per process
    live: dict[str, int] | None = None                        # --live: the view's counts


def run_time(monitor: Any, no_plant: bool) -> float:
    """Seconds of the run observed: sim time, or on a robot from the first sample."""
    if no_plant and monitor.first is not None:
        return monitor.latest_time() - monitor.first[1] * 1e-9
    return monitor.latest_time()


def run_info(args: argparse.Namespace, duration: float) -> dict:
    """What a bag needs so that ``mower-report`` scores it like this run."""
    return {'scenario': args.scenario, 'profile': args.profile, 'params': list(args.params),
            'set': list(args.set), 'duration': duration, 'pacing': args.pacing,
            'no_plant': bool(args.no_plant)}


class StreamScore:
    """``--stream``: the monitor scores chunk by chunk, as ``mower-sim run --stream`` does
    (``scenarios.stream_score``), writes ``--traces`` as it goes and, with ``--plot``,
    gathers the figure in memory of fixed size (``stream_figure.StreamFigure``)."""

    def __init__(self, config: Config, monitor: Any, args: argparse.Namespace) -> None:
        from mower_sim.offline.scenarios import stream_score
        from mower_sim.offline.streaming import observed_chunk
        from mower_sim.records.traces import TraceFile
        from mower_sim.offline.stream_figure import StreamFigure
        self.args = args
        self.path: Any = None
        self.score = stream_score(config)
        plant = config.build('sim_plant')
        self.figure = StreamFigure(self.score, plant.period_ns * 1e-9,
                                   plant.period_ns * plant.odom_every * 1e-9) \
            if args.plot else None
        sink_to = self.figure if self.figure is not None else self.score
        self.trace_file = TraceFile(args.traces) if args.traces else None

        def sink(chunk: dict[str, np.ndarray]) -> None:
            sink_to(*observed_chunk(chunk))
            if self.trace_file is not None:
                self.trace_file.add(chunk)
        monitor.stream(sink, STREAM_CHUNK_NS, relative=args.no_plant)

    def discard(self) -> None:
        """A failed run leaves no half-written traces behind."""
        if self.trace_file is not None:
            self.trace_file.discard()

    def summary(self, config: Config, duration: float, held: tuple[int, int]) -> dict[str, Any]:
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
        self.path = path
        return streamed_summary(self.args.scenario, self.args.profile, duration, path,
                                self.score)


def _close_bag(args: argparse.Namespace, monitor: Any, bag: Any, duration: float,
               then: str = '') -> None:
    monitor.write_run_info(run_info(args, duration))
    bag.close()
    print(f'mower-launch: recorded {sum(bag.counts.values())} messages of '
          f'{len(bag.counts)} topics in {args.record}{then}', file=sys.stderr)


def report_run(args: argparse.Namespace, config: Config, monitor: Any, bag: Any,
               duration: float, facts: RunFacts, stream: StreamScore | None) -> int:
    """Print the table (and write the JSON, traces, bag) from what the monitor holds;
    exit 3 if the run could not keep up or its figures rest on incomplete data."""
    a = args
    lockstep = a.pacing == 'lockstep'
    plant = config.build('sim_plant')
    lost = monitor.states_lost(from_first=a.no_plant)   # a robot does not wait for it
    if stream is not None:
        monitor.finish_stream()
        traces: dict[str, np.ndarray] = {}
        held = monitor.streamed['motor'], monitor.streamed['tracking']
    else:
        traces = monitor.arrays(relative=a.no_plant, release=True)   # the store is done
        held = len(traces['t']), len(traces['t_kin'])
    if bag is not None:
        _close_bag(a, monitor, bag, duration)
    completeness = observed_completeness(*held, plant.period_ns, plant.odom_every,
                                         duration if lockstep else None, lost,
                                         monitor.encoder_samples())
    try:
        summary = stream.summary(config, duration, held) if stream is not None else \
            summary_from_traces(a.scenario, a.profile, config, duration, traces)
    except MowerError as err:
        print(f'mower-launch: error: {err}', file=sys.stderr)
        return EXIT_INCOMPLETE
    graph = {'pacing': a.pacing, 'layout': a.layout, 'composed': a.layout != 'processes',
             'wall_time_s': facts.wall_time, 'real_time_factor': monitor.stepping_rate(),
             **completeness,
             'unclean_stops': list(facts.unclean),
             'dev_shm_zombies_removed': len(facts.zombies_removed),
             'node_rss_MB': facts.rss, 'launcher_rss_MB': peak_rss_mb(os.getpid()),
             **({'monitor_rows_held_max': monitor.held_max} if stream is not None else {}),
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
        graph['realtime'] = rt = realtime_figures(monitor)
        if 'slip_note' in rt:
            print(f'mower-launch: note: sim time slipped {rt.get("sim_time_slip_s", 0.0):.2f} '
                  f's, {rt.get("slip_fraction", 0.0):.1%} of the wall time'
                  f'{rt["slip_note"][len("sim time slipped"):]}', file=sys.stderr)
        if rt.get('keeping_up') != 'yes':
            problems.append('the realtime run did not keep up: '
                            f'{rt.get("problem", "no plant diagnostics")}')
    if facts.live is not None:
        graph['live'] = facts.live
    graph['complete'] = not problems
    summary['graph'] = graph
    from mower_sim.reports.scenario_report import print_summary
    print_summary(summary, a.json)
    if a.traces and stream is None:
        np.savez(a.traces, **traces)     # type: ignore[arg-type]
    title = f'{a.scenario} ({a.profile}), mower-launch --layout {a.layout}'
    if a.plot and stream is None and len(traces['t']) and len(traces['t_kin']):
        from mower_sim.reports.report_bag import plot_observed
        plot_observed(traces, config, Path(a.plot), title)
    if a.plot and stream is not None and stream.figure is not None:
        from mower_sim.reports.scenario_report import plot_streamed
        plot_streamed(stream.figure, stream.path, config, Path(a.plot), title)
    for problem in problems:
        print(f'mower-launch: error: {problem}', file=sys.stderr)
    return EXIT_INCOMPLETE if problems else 0


def report_calibration(args: argparse.Namespace, monitor: Any, bag: Any,
                       duration: float) -> int:
    """A calibration run has no tracking metrics: say what was recorded, and what next."""
    traces = monitor.arrays(relative=True, release=True)
    answered = len(traces['t'])
    if bag is not None:
        _close_bag(args, monitor, bag, duration,
                   f'; identify the motors with mower-calibrate {args.record}')
    else:
        print('mower-launch: calibration run without --record: nothing to identify from',
              file=sys.stderr)
    print(f'calibration: {answered} encoder samples answered, complete: '
          f'{"yes" if monitor.mission_complete else "no"}')
    if not monitor.mission_complete:
        print(f'mower-launch: error: the excitation sequence was not over after '
              f'{CALIBRATION_WALL_FACTOR:g} times its duration of wall time: the driver '
              f'published {run_time(monitor, True):.2f} s of encoder samples',
              file=sys.stderr)
    return 0 if monitor.mission_complete else EXIT_INCOMPLETE
