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
from mower_sim.bag import read_bag
from mower_sim.command import Parser
from mower_sim.config import add_config_arguments, load_config


def report(bag: Path, scenario: str | None = None, profile: str | None = None,
           sets: Sequence[str] = (), params: Sequence[str] = ()) -> tuple[dict, dict]:
    """The ``mower-sim`` JSON summary of the run in ``bag``, and its traces."""
    from mower_sim.run_figures import summary_from_traces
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
    return summary, arrays


def _plot(arrays: dict[str, np.ndarray], out: Path, title: str) -> None:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(3, 1, figsize=(9, 8), sharex=False)
    for name in ('x_error', 'y_error', 'heading_error'):
        ax[0].plot(arrays['t_kin'], arrays[name], label=name)
    ax[0].set_ylabel('tracking error [m, rad]')
    ax[0].legend()
    for wheel in ('left', 'right'):
        ax[1].plot(arrays['t'], arrays[f'voltage_{wheel}'], label=f'U {wheel}')
        ax[2].plot(arrays['t'], arrays[f'speed_{wheel}'], label=f'speed {wheel}')
    ax[1].set_ylabel('voltage [V]')
    ax[2].set_ylabel('wheel speed [rad/s]')
    ax[2].set_xlabel('t [s]')
    for a in ax:
        a.grid(True, alpha=0.3)
    ax[1].legend()
    ax[2].legend()
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)


def build_parser() -> Parser:
    p = Parser(prog='mower-report', description=__doc__.split('\n\n')[0])
    p.add_argument('bag', help='folder of a rosbag2 bag (metadata.yaml + .mcap)')
    p.add_argument('--scenario', help='scenario the run is scored against (default: the bag\'s)')
    add_config_arguments(p, None, "profile (default: the bag's, else realizable)")
    p.add_argument('--json', metavar='OUT', help='write the metrics as JSON')
    p.add_argument('--plot', metavar='OUT.png', help='write a figure')
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    from mower_sim.report import print_summary
    try:
        summary, arrays = report(Path(args.bag), args.scenario, args.profile, args.set,
                                 args.params)
    except (MowerError, FileNotFoundError) as err:
        print(f'mower-report: error: {err}', file=sys.stderr)
        return 2
    summary = print_summary(summary, args.json)
    if args.plot:
        _plot(arrays, Path(args.plot), f'{summary["scenario"]} ({summary["profile"]})')
    return 0


if __name__ == '__main__':
    sys.exit(main())
