"""Parameter sweeps and Monte Carlo robustness checks, run in parallel processes.

``mower-sim sweep``: every point of a grid of ``--grid node.param=v1,v2,...`` axes is one
offline run; the table lists each point's metrics and the objective, and the best point is the
one with the smallest objective among those that stay in band.

``mower-sim montecarlo``: seeded cases of plant mismatch (the controllers keep the nominal
model) on the circle and the whole detour, each checked against the bands of docs/bands.md.

Both run their cases in local worker processes, or on a Dask cluster with ``--scheduler
ADDRESS`` (``dask.distributed``). Each case is a pure function of its parameters (every seed is
drawn before the cases are sent), so the results are the same either way.
"""

from __future__ import annotations

import itertools
import math
import os
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from typing import Any

import numpy as np

from mower_control.errors import ParameterError
from mower_control.laws.motor_model import MotorParams
from mower_sim.offline.bands import (BANDS, BATTERY_V, SENSING_BANDS, TRUE_HEADING_RAD,
                                     TRUE_POSITION_M)


def parse_grid(items: list[str]) -> list[tuple[str, list[str]]]:
    """``['motors.eso_bandwidth=40,60']`` -> ``[('motors.eso_bandwidth', ['40', '60'])]``."""
    axes = []
    for item in items:
        if '=' not in item:
            raise ParameterError(f'--grid {item!r}: expected node.param=v1,v2,...')
        key, values = item.split('=', 1)
        axes.append((key, [v for v in values.split(',') if v]))
    return axes


def lookup(summary: dict, dotted: str) -> Any:
    node: Any = summary
    for part in dotted.split('.'):
        node = node.get(part) if isinstance(node, dict) else None
    return node


def objective_of(summary: dict, objective: str) -> float:
    """The objective of one run; inf if it does not stay in band or never settles.

    ``settle`` (default) is the largest of the x, y and theta settle times.
    """
    if summary.get('in_band_until_end') is False:
        return math.inf
    if objective == 'settle':
        values = [summary['settle_time_s'][k] for k in ('x', 'y', 'theta')]
    else:
        values = [lookup(summary, objective)]
    if any(v is None for v in values):
        return math.inf
    return float(max(values))


def _run(job: tuple) -> dict:
    """One ``(scenario, profile, sets[, params files])`` job's summary."""
    scenario, profile, sets, *rest = job
    params = rest[0] if rest else []
    from mower_sim.config.files import load_config
    from mower_sim.reports.scenario_report import to_jsonable
    from mower_sim.offline.scenarios import run_scenario
    config = load_config(scenario, profile, params, sets=sets)
    summary = to_jsonable(run_scenario(scenario, profile, config).summary)
    summary['worker_pid'] = os.getpid()
    return summary


def run_parallel(jobs: list, workers: int, label: str,
                 scheduler: str | None = None) -> list[dict]:
    """Run ``(scenario, profile, sets)`` jobs, results in the jobs' order; progress on stderr
    as each one finishes.

    ``scheduler``: the address of a Dask scheduler (``tcp://host:8786``) whose workers run
    this project's environment; None runs ``workers`` local processes.
    """
    if scheduler:
        return _run_on_cluster(jobs, scheduler, label)
    results: list[dict | None] = [None] * len(jobs)
    import multiprocessing
    context = multiprocessing.get_context('spawn')     # fresh interpreters: no forked state
    with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
        futures = {pool.submit(_run, job): i for i, job in enumerate(jobs)}
        for done, future in enumerate(as_completed(futures), 1):
            results[futures[future]] = future.result()
            _progress(label, done, len(jobs))
    sys.stderr.write('\n')
    return results  # type: ignore[return-value]


def _progress(label: str, done: int, total: int) -> None:
    sys.stderr.write(f'\r{label}: {done} / {total} runs')
    sys.stderr.flush()


# How long to wait for the scheduler to answer before giving up [s].
CONNECT_TIMEOUT_S = 10.0


def _run_on_cluster(jobs: list, scheduler: str, label: str) -> list[dict]:
    """The same jobs on the workers of the Dask scheduler at ``scheduler``."""
    from distributed import Client
    from distributed import as_completed as cluster_completed
    try:
        client = Client(scheduler, timeout=CONNECT_TIMEOUT_S)
    except (OSError, TimeoutError, ValueError) as err:
        raise ParameterError(f'--scheduler {scheduler}: no Dask scheduler answered within '
                             f'{CONNECT_TIMEOUT_S:g} s ({err})') from None
    results: list[dict | None] = [None] * len(jobs)
    with client:
        # pure=False: every job runs, even two with equal arguments.
        futures = client.map(_run, jobs, pure=False)
        index = {future.key: i for i, future in enumerate(futures)}
        for done, future in enumerate(cluster_completed(futures), 1):
            results[index[future.key]] = future.result()
            _progress(label, done, len(jobs))
    sys.stderr.write('\n')
    return results  # type: ignore[return-value]


def sweep(scenario: str, profile: str, grid: list[str], sets: list[str], objective: str,
          workers: int, scheduler: str | None = None,
          params: tuple[str, ...] = ()) -> tuple[list[dict], int]:
    """Run the grid (``params``: parameter files of every point, e.g. a robot's sensing);
    return its rows and the index of the best one."""
    axes = parse_grid(grid)
    points = list(itertools.product(*[values for _, values in axes]))
    jobs = [(scenario, profile, sets + [f'{key}={v}' for (key, _), v in zip(axes, point)],
             list(params))
            for point in points]
    summaries = run_parallel(jobs, workers, 'sweep', scheduler)
    rows: list[dict[str, Any]] = []
    for point, summary in zip(points, summaries):
        rows.append({'point': dict(zip([k for k, _ in axes], point)),
                     'objective': objective_of(summary, objective), 'summary': summary})
    best = int(np.argmin([r['objective'] for r in rows]))
    return rows, best


def sweep_table(rows: list[dict], best: int, objective: str) -> str:
    keys = list(rows[0]['point'])
    head = keys + ['settle x [s]', 'settle y [s]', 'settle theta [s]', 'in band',
                   'jitter L [V]', objective]
    lines = ['| ' + ' | '.join(head) + ' |', '|' + '---|' * len(head)]
    for i, r in enumerate(rows):
        s = r['summary']
        cells = [r['point'][k] for k in keys] + [
            _fmt(s['settle_time_s']['x']), _fmt(s['settle_time_s']['y']),
            _fmt(s['settle_time_s']['theta']), 'yes' if s['in_band_until_end'] else 'no',
            _fmt(s['voltage_jitter_V']['left']), _fmt(r['objective'])]
        lines.append('| ' + ' | '.join(str(c) for c in cells) + ' |' +
                     (' <- best' if i == best else ''))
    return '\n'.join(lines)


def _fmt(v: Any) -> str:
    if v is None:
        return 'null'
    if isinstance(v, float):
        return 'inf' if math.isinf(v) else f'{v:.4g}'
    return str(v)


# -- Monte Carlo -----------------------------------------------------------------------------
@dataclass(frozen=True)
class Mismatch:
    """Relative plant-parameter spreads (uniform, per wheel)."""

    damping: float = 0.5          # B +-50 %
    inertia: float = 0.2          # J +-20 %
    torque_low: float = 0.1       # k_t -10 % ... 0
    resistance: float = 0.1       # R +-10 % (ours: winding temperature)
    emf: float = 0.05             # k_v +-5 % (ours)


# The plant's nominal motor (the paper's, ``MotorParams``), which the spreads scale.
NOMINAL = {key: getattr(MotorParams(), key) for key in
           ('damping', 'inertia', 'torque_constant', 'resistance', 'emf_constant')}


def calibrated_sets(sets: list[str]) -> list[str]:
    """The controllers given the plant's own motors: what an exact calibration
    (``mower-calibrate``) would give them."""
    out = []
    for item in sets:
        head, _, value = item.partition('=')
        parts = head.split('.')
        if parts[0] == 'sim_plant' and parts[1] in ('left_motor', 'right_motor'):
            wheel = parts[1].split('_')[0]
            out.append(f'{wheel}_motor_controller.model.{parts[2]}={value}')
    return out


def mismatch_sets(rng: np.random.Generator, spread: Mismatch) -> tuple[list[str], dict]:
    sets, factors = [], {}
    for wheel in ('left', 'right'):
        f = {'damping': rng.uniform(1 - spread.damping, 1 + spread.damping),
             'inertia': rng.uniform(1 - spread.inertia, 1 + spread.inertia),
             'torque_constant': rng.uniform(1 - spread.torque_low, 1.0),
             'resistance': rng.uniform(1 - spread.resistance, 1 + spread.resistance),
             'emf_constant': rng.uniform(1 - spread.emf, 1 + spread.emf)}
        for key, factor in f.items():
            sets.append(f'sim_plant.{wheel}_motor.{key}={NOMINAL[key] * factor!r}')
            factors[f'{wheel}.{key}'] = factor
    seed = int(rng.integers(1, 2 ** 31 - 1))
    sets.append(f'sim_plant.disturbance.seed={seed}')
    sets.append(f'sim_plant.sensing.seed={seed}')       # streams of their own (sensing.py)
    factors['noise_seed'] = seed
    return sets, factors


def check_bands(scenario: str, summary: dict) -> dict[str, bool]:
    """Pass or fail per band (mower_sim.offline.bands); a run with sensing (it has a true pose) is
    held to ``SENSING_BANDS`` and to the true pose's bands too."""
    sensing = 'true_max_position_error_m' in summary
    bands = (SENSING_BANDS if sensing else BANDS)[scenario]
    s = summary['settle_time_s']
    within = lambda v, b: v is not None and v <= b  # noqa: E731
    truth = {} if not sensing else {
        'true_position': within(summary['true_max_position_error_m'], TRUE_POSITION_M),
        'true_heading': within(summary['true_max_heading_error_rad'], TRUE_HEADING_RAD)}
    return {**truth, 'settle_x': within(s['x'], bands.settle_x),
            'settle_y': within(s['y'], bands.settle_y),
            'settle_theta': within(s['theta'], bands.settle_theta),
            'in_band': bool(summary['in_band_until_end']),
            'voltage': max(summary['peak_abs_voltage_V'].values()) <= BATTERY_V + 1e-9,
            'jitter': all(v is not None and v <= bands.jitter
                          for v in summary['voltage_jitter_V'].values()),
            'transient_ripple': all(v is not None and v <= bands.transient_ripple
                                    for v in summary['transient_ripple_V'].values())}


def montecarlo(cases: int, seed: int, workers: int,
               scenarios: tuple[str, ...] = ('circle', 'detour'),
               spread: Mismatch = Mismatch(), scheduler: str | None = None,
               sets: tuple[str, ...] = (), calibrated: bool = False,
               params: tuple[str, ...] = ()) -> list[dict]:
    """``cases`` seeded mismatched plants on each scenario; ``sets`` overrides the
    controllers' parameters in every case (a design to check against the same plants);
    ``calibrated`` gives the controllers each plant's own motors instead of the nominal ones;
    ``params``: parameter files of every case (``config/sensing/rtk.yaml``: a robot's own
    sensing, whose noise each case draws anew with its noise seed)."""
    rng = np.random.default_rng(seed)
    drawn = [mismatch_sets(rng, spread) for _ in range(cases)]
    jobs = [(sc, 'realizable',
             list(sets) + case + (calibrated_sets(case) if calibrated else []),
             list(params))
            for case, _ in drawn for sc in scenarios]
    results = run_parallel(jobs, workers, 'montecarlo', scheduler)
    rows: list[dict[str, Any]] = []
    for i, (_, factors) in enumerate(drawn):
        row = {'case': i, 'factors': factors}
        for j, sc in enumerate(scenarios):
            summary = results[i * len(scenarios) + j]
            row[sc] = {'summary': summary, 'bands': check_bands(sc, summary)}
        rows.append(row)
    return rows


def montecarlo_table(rows: list[dict],
                     scenarios: tuple[str, ...] = ('circle', 'detour')) -> str:
    head = ['case', 'B L/R', 'J L/R', 'k_t L/R', 'R L/R']
    for sc in scenarios:
        head += [f'{sc} x/y/theta [s]', f'{sc} pass']
    lines = ['| ' + ' | '.join(head) + ' |', '|' + '---|' * len(head)]
    for r in rows:
        f = r['factors']
        cells = [str(r['case'])] + [f'{f[f"left.{k}"]:.2f}/{f[f"right.{k}"]:.2f}' for k in
                                    ('damping', 'inertia', 'torque_constant', 'resistance')]
        for sc in scenarios:
            s = r[sc]['summary']['settle_time_s']
            cells.append('/'.join(_fmt(s[k]) for k in ('x', 'y', 'theta')))
            failed = [k for k, ok in r[sc]['bands'].items() if not ok]
            cells.append('pass' if not failed else 'FAIL: ' + ', '.join(failed))
        lines.append('| ' + ' | '.join(cells) + ' |')
    lines.append('')
    for sc in scenarios:
        bands = list(rows[0][sc]['bands'])
        counts = ', '.join(f'{b} {sum(r[sc]["bands"][b] for r in rows)}/{len(rows)}'
                           for b in bands)
        lines.append(f'{sc}: {counts}')
    return '\n'.join(lines)


def default_workers() -> int:
    return max(1, os.cpu_count() or 1)
