"""``mower-sim``: run scenarios offline, reproduce the paper, benchmark, study, fit the damping."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

from mower_control.errors import MowerError
from mower_msgs_py.errors import EXIT_BAD_INPUT
from mower_sim.command import Parser
from mower_sim.config.files import add_config_arguments, load_config, scenario_help
from mower_sim.reports.outputs import output_file

SCENARIOS = ('motor_step', 'motor_disturbance', 'circle', 'detour')
SCHEDULER_HELP = ('run the cases on the Dask cluster of this scheduler (tcp://host:8786), '
                  'whose workers run this project\'s environment; default: local processes')


def _run(args: argparse.Namespace) -> int:
    from mower_sim.reports.scenario_report import plot, plot_streamed, print_summary
    from mower_sim.offline.scenarios import run_scenario, run_streaming, run_streaming_figure
    config = load_config(args.scenario, args.profile, args.params, args.set)
    title = f'{args.scenario} ({args.profile})'
    if args.stream and args.plot:
        summary, figure, path = run_streaming_figure(args.scenario, args.profile, config,
                                                     progress=True)
        print_summary(summary, args.json)
        plot_streamed(figure, path, config, Path(args.plot), title)
        return 0
    if args.stream:
        print_summary(run_streaming(args.scenario, args.profile, config, progress=True),
                      args.json)
        return 0
    result = run_scenario(args.scenario, args.profile, config, progress=True)
    print_summary(result.summary, args.json)
    if args.plot:
        plot(result, config, Path(args.plot), title)
    return 0


def _reproduce(args: argparse.Namespace) -> int:
    from mower_sim.reports.scenario_report import plot, reproduction_table, to_jsonable, write_json
    from mower_sim.offline.scenarios import run_scenario
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    results = {}
    figures = {'motor_step': 'fig09-11_motor_step', 'motor_disturbance': 'fig12-13_disturbance',
               'circle': 'fig14_circle', 'detour': 'fig15_detour'}
    for scenario in SCENARIOS:
        for profile in ('paper', 'realizable'):
            if scenario.startswith('motor') and profile == 'realizable':
                continue  # the speed-loop figures are the paper's laws as printed
            t0 = time.monotonic()
            sys.stderr.write(f'{scenario} ({profile}) ...\n')
            config = load_config(scenario, profile)
            result = run_scenario(scenario, profile, config, progress=True)
            summary = to_jsonable(result.summary)
            results[(scenario, profile)] = summary
            write_json(out / f'{scenario}_{profile}.json', summary)
            plot(result, config, out / f'{figures[scenario]}_{profile}.png',
                 f'{scenario} ({profile})')
            sys.stderr.write(f'  done in {time.monotonic() - t0:.1f} s\n')
    # The detour with the faster turns as well (the paper prints "app. 0.01 m/s").
    config = load_config('detour', 'realizable',
                         sets=['trajectory_publisher.detour.turn_speed=0.1'])
    summary = to_jsonable(run_scenario('detour', 'realizable', config).summary)
    write_json(out / 'detour_realizable_turn0.1.json', summary)
    table = reproduction_table(results)
    (out / 'reproduction.md').write_text(table + '\n')
    print(table)
    return 0


def _print_figures(figures: dict[str, Any], json_path: str | None) -> int:
    """A benchmark's figures as two columns (and as JSON to ``json_path``)."""
    from mower_sim.reports.scenario_report import write_json
    width = max(len(k) for k in figures)
    for key, value in figures.items():
        print(f'{key:<{width}}  {value:.4g}' if isinstance(value, float) else
              f'{key:<{width}}  {value}')
    if json_path:
        write_json(Path(json_path), figures)
    return 0


def _bench(args: argparse.Namespace) -> int:
    from mower_sim.studies.bench import run_bench
    return _print_figures(run_bench(), None)


def _bench_lawn(args: argparse.Namespace) -> int:
    from mower_sim.studies.lawn_bench import run_lawn_bench
    return _print_figures(run_lawn_bench(args.minutes), args.json)


def _bench_monitor(args: argparse.Namespace) -> int:
    from mower_sim.studies.monitor_bench import run_monitor_bench
    return _print_figures(run_monitor_bench(args.minutes, args.hours), args.json)


def _bench_graph(args: argparse.Namespace) -> int:
    from mower_sim.studies.graph_bench import run_graph_bench
    from mower_sim.reports.scenario_report import print_summary
    print_summary(run_graph_bench(args.duration, args.realtime), args.json)
    return 0


def _sweep(args: argparse.Namespace) -> int:
    from mower_sim.studies.tuning import sweep, sweep_table
    rows, best = sweep(args.scenario, args.profile, args.grid, args.set, args.objective,
                       args.workers, args.scheduler, params=tuple(args.params))
    print(sweep_table(rows, best, args.objective))
    point = ', '.join(f'{k}={v}' for k, v in rows[best]['point'].items())
    print(f'best: {point} ({args.objective} = {rows[best]["objective"]:.4g})')
    if args.json:
        from mower_sim.reports.scenario_report import to_jsonable, write_json
        write_json(Path(args.json), to_jsonable({'rows': rows, 'best': best}))
    return 0


def _sweep_angles(args: argparse.Namespace) -> int:
    from mower_sim.studies.angle_sweep import shortfalls, sweep, sweep_table
    rows = sweep(args.scenario, args.profile, args.params, args.set, args.steps, args.run,
                 args.workers, args.coverage)
    print(sweep_table(rows))
    if args.json:
        from mower_sim.reports.scenario_report import to_jsonable, write_json
        write_json(Path(args.json), to_jsonable(rows))
    return 1 if any(shortfalls(r) for r in rows) else 0


def _montecarlo(args: argparse.Namespace) -> int:
    from mower_sim.studies.tuning import montecarlo, montecarlo_table
    rows = montecarlo(args.cases, args.seed, args.workers, scheduler=args.scheduler,
                      sets=tuple(args.set), calibrated=args.calibrated,
                      params=tuple(args.params))
    print(montecarlo_table(rows))
    if args.json:
        from mower_sim.reports.scenario_report import to_jsonable, write_json
        write_json(Path(args.json), to_jsonable(rows))
    failed = sum(1 for r in rows for sc in ('circle', 'detour')
                 if not all(r[sc]['bands'].values()))
    return 0 if failed == 0 or not args.strict else 1


def _chattering(args: argparse.Namespace) -> int:
    from mower_sim.studies.chattering import (chattering_summary, measure, plot_circle_voltages,
                                              table)
    from mower_sim.reports.scenario_report import write_json
    rows, circles = measure()
    print(table(rows))
    if args.json:
        write_json(Path(args.json), chattering_summary(rows))
    if args.plot:
        plot_circle_voltages(circles, Path(args.plot))
    return 0


def _fit(args: argparse.Namespace) -> int:
    from mower_sim.studies.damping_fit import fit_damping, pi_overshoot
    b = fit_damping(args.overshoot)
    print(f'damping B = {b:.4f} N m s/rad gives a PI overshoot of {pi_overshoot(b):.3f} %')
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog='mower-sim', description=__doc__)
    sub = parser.add_subparsers(dest='command', required=True)
    run = sub.add_parser('run', help='simulate one scenario and print its metrics')
    run.add_argument('scenario', help=scenario_help())
    add_config_arguments(run)
    run.add_argument('--json', type=output_file, metavar='OUT', help='write the metrics as JSON')
    run.add_argument('--plot', type=output_file, metavar='OUT.png', help='write a figure')
    run.add_argument('--stream', action='store_true',
                     help='score chunk by chunk, keeping no traces: the memory of one chunk '
                          'for a mission of hours (no steady-state jitter); with --plot the '
                          'figure is gathered chunk by chunk too (traces as envelopes)')
    run.set_defaults(func=_run)
    rep = sub.add_parser('reproduce', help='every scenario, the table against the paper, figures')
    rep.add_argument('--out', default='reproduction', help='output folder')
    rep.set_defaults(func=_reproduce)
    bench = sub.add_parser('bench', help='step costs and the whole detour\'s real-time factor')
    bench.set_defaults(func=_bench)
    bl = sub.add_parser('bench-lawn', help='planning time of a hectare with ten keep-out '
                        'zones; real-time factor and peak memory of streamed missions of '
                        '--minutes and six times as long')
    bl.add_argument('--minutes', type=float, default=10.0,
                    help='the shorter mission [min] (default 10: the longer is an hour)')
    bl.add_argument('--json', type=output_file, metavar='OUT', help='write the figures as JSON')
    bl.set_defaults(func=_bench_lawn)
    bm = sub.add_parser('bench-monitor', help='the launcher\'s peak memory over lockstep '
                        'lawn missions of --minutes and --hours (mower-launch --stream), and '
                        'their metrics against the offline streamed runs')
    bm.add_argument('--minutes', type=float, default=10.0, help='the short mission [min]')
    bm.add_argument('--hours', type=float, default=3.0, help='the long mission [h]')
    bm.add_argument('--json', type=output_file, metavar='OUT', help='write the figures as JSON')
    bm.set_defaults(func=_bench_monitor)
    bg = sub.add_parser('bench-graph', help='the node graph: steps/s of each layout against '
                        'the floor, realtime latency (with a slow observer, on one core), '
                        'memory, /dev/shm residue')
    bg.add_argument('--json', type=output_file, metavar='OUT', help='write the figures as JSON')
    bg.add_argument('--duration', type=float, default=20.0, help='lockstep run length [s]')
    bg.add_argument('--realtime', type=float, default=10.0, help='realtime run length [s]')
    bg.set_defaults(func=_bench_graph)
    from mower_sim.studies.tuning import default_workers
    sa = sub.add_parser('sweep-angles', help='a lawn planned (and with --run mown, streamed) '
                        'at every stripe angle k pi / --steps: mission time, coverage, bands; '
                        'exit 1 if an angle is refused or, mown, falls short (a band, the free '
                        'space, 99 %% of the reachable area)')
    sa.add_argument('scenario', help='a lawn scenario: lawn, lawn_hectare or a YAML file')
    add_config_arguments(sa)
    sa.add_argument('--steps', type=int, default=12, help='angles in pi (default 12: pi/12)')
    sa.add_argument('--run', action='store_true', help='mow each plan too (offline, streamed)')
    sa.add_argument('--no-coverage', dest='coverage', action='store_false',
                    help="leave out the plan's own coverage (a minute per angle on a hectare)")
    sa.add_argument('--workers', type=int, default=default_workers(), help='processes')
    sa.add_argument('--json', type=output_file, metavar='OUT', help='write the rows as JSON')
    sa.set_defaults(func=_sweep_angles)
    sw = sub.add_parser('sweep', help='a parameter grid in parallel processes; table and '
                        'best point')
    sw.add_argument('scenario', help=scenario_help())
    sw.add_argument('--profile', default='realizable', help='paper or realizable (default)')
    sw.add_argument('--grid', action='append', required=True, metavar='NODE.PARAM=V1,V2',
                    help='one axis of the grid (repeatable)')
    sw.add_argument('--set', action='append', default=[], metavar='NODE.PARAM=VALUE',
                    help='override one parameter in every point of the grid (repeatable)')
    sw.add_argument('--params', action='append', default=[], metavar='FILE',
                    help='a parameter file of every point (repeatable), e.g. '
                         'config/sensing/rtk.yaml: a robot\'s own sensing')
    sw.add_argument('--objective', default='settle',
                    help='settle (largest settle time, default) or a JSON key to minimise')
    sw.add_argument('--workers', type=int, default=default_workers(),
                    help='parallel processes (default: one per core)')
    sw.add_argument('--json', type=output_file, metavar='OUT',
                    help='write every point and the best as JSON')
    sw.add_argument('--scheduler', metavar='ADDRESS', help=SCHEDULER_HELP)
    sw.set_defaults(func=_sweep)
    mc = sub.add_parser('montecarlo', help='seeded plant mismatch on the realizable profile; '
                        'pass/fail per band')
    mc.add_argument('--cases', type=int, default=50, help='number of mismatched plants (50)')
    mc.add_argument('--seed', type=int, default=2022, help='seed of the draws (2022)')
    mc.add_argument('--workers', type=int, default=default_workers(),
                    help='parallel processes (default: one per core)')
    mc.add_argument('--json', type=output_file, metavar='OUT', help='write every case as JSON')
    mc.add_argument('--strict', action='store_true', help='exit 1 if any case fails a band')
    mc.add_argument('--scheduler', metavar='ADDRESS', help=SCHEDULER_HELP)
    mc.add_argument('--set', action='append', default=[], metavar='NODE.PARAM=VALUE',
                    help='override a controller parameter in every case (repeatable)')
    mc.add_argument('--calibrated', action='store_true',
                    help='give the controllers each case\'s own motors (an exact calibration)')
    mc.add_argument('--params', action='append', default=[], metavar='FILE',
                    help='a parameter file of every case (repeatable), e.g. '
                         'config/sensing/rtk.yaml: a robot\'s own sensing')
    mc.set_defaults(func=_montecarlo)
    ch = sub.add_parser('chattering', help='voltage ripple before and after the smoothing of '
                                           'docs/chattering.md, and its figure')
    ch.add_argument('--json', type=output_file, metavar='OUT', help='write the rows as JSON')
    ch.add_argument('--plot', type=output_file, metavar='OUT.png',
                    help='the circle\'s voltages, before and after')
    ch.set_defaults(func=_chattering)
    fit = sub.add_parser('fit-damping', help='fit B to the PI overshoot of Fig. 9')
    fit.add_argument('--overshoot', type=float, default=9.45, help='target overshoot [%%]')
    fit.set_defaults(func=_fit)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except MowerError as err:
        print(f'mower-sim: error: {err}', file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == '__main__':
    sys.exit(main())
