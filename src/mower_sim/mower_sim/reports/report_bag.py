"""``mower-report BAG``: the metrics table, JSON and plots of a run, from its rosbag2 bag.

Works on any bag of the suite's topics (``<wheel>_wheel/controller_state`` and
``tracking_error``): one recorded by ``mower-launch --record`` says itself which scenario,
profile and overrides it was scored against (topic ``mower_run``); for a bag from a robot give
them with ``--scenario``/``--profile``/``--set``.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Sequence

import numpy as np

from mower_control.errors import MowerError
from mower_msgs_py.errors import EXIT_BAD_INPUT
from mower_sim.records.bag import read_bag
from mower_sim.command import Parser
from mower_sim.config.files import Config, add_config_arguments, load_config, scenario_help
from mower_sim.reports.outputs import output_file


def report(bag: Path, scenario: str | None = None, profile: str | None = None,
           sets: Sequence[str] = (), params: Sequence[str] = ()
           ) -> tuple[dict, dict, Config]:
    """The ``mower-sim`` JSON summary of the run in ``bag``, its traces and its config."""
    from mower_sim.reports.run_metrics import summary_from_traces
    traces, info, counts = read_bag(bag)
    info = dict(info or {})
    scenario = scenario or info.get('scenario')
    profile = profile or info.get('profile') or 'realizable'
    if not scenario:
        raise MowerError(f'{bag}: no mower_run record in the bag; give --scenario')
    config = load_config(scenario, profile, list(params) or info.get('params', []),
                         list(sets) or info.get('set', []))
    arrays = traces.arrays(relative=bool(info.get('no_plant')) or not info)
    if len(arrays['t']) == 0 or len(arrays['t_kin']) == 0:
        raise MowerError(f'{bag}: no controller_state or tracking_error messages')
    duration = info.get('duration') or float(arrays['t'][-1])
    summary = summary_from_traces(scenario, profile, config, duration, arrays)
    summary['bag'] = {'path': str(bag), 'messages': int(sum(counts.values())),
                      'topics': len(counts), 'motor_samples': int(len(arrays['t'])),
                      'tracking_samples': int(len(arrays['t_kin']))}
    return summary, arrays, config


def plot_observed(arrays: dict[str, np.ndarray], config: Config, out: Path, title: str) -> None:
    """The tracking figure of ``mower-sim --plot`` from observed traces (a bag, the monitor)."""
    from mower_sim.reports.scenario_report import observed_figure_traces, plot_tracking_traces
    plot_tracking_traces(observed_figure_traces(arrays, config), out, title,
                         config.build('left_motor_controller').voltage_limit)


def build_parser() -> Parser:
    p = Parser(prog='mower-report', description=__doc__.split('\n\n')[0])
    p.add_argument('bag', help='folder of a rosbag2 bag (metadata.yaml + .mcap)')
    p.add_argument('--scenario', help='scenario the run is scored against (default: the bag\'s): '
                   + scenario_help())
    add_config_arguments(p, None, "profile (default: the bag's, else realizable)")
    p.add_argument('--json', type=output_file, metavar='OUT', help='write the metrics as JSON')
    p.add_argument('--plot', type=output_file, metavar='OUT.png', help='write a figure')
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    from mower_sim.reports.scenario_report import print_summary
    try:
        summary, arrays, config = report(Path(args.bag), args.scenario, args.profile,
                                         args.set, args.params)
    except (MowerError, FileNotFoundError) as err:
        print(f'mower-report: error: {err}', file=sys.stderr)
        return EXIT_BAD_INPUT
    summary = print_summary(summary, args.json)
    if args.plot:
        plot_observed(arrays, config, Path(args.plot),
                      f'{summary["scenario"]} ({summary["profile"]}), from {args.bag}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
