"""``mower-sim sweep-angles``: a lawn planned, and mown, at every stripe angle of a step.

For each angle ``k pi / steps`` (k = 0 ... steps - 1) of a lawn scenario, the plan at that
angle (``auto_stripe_angle`` off): its mission time, the coverage of its reference path (the
plan's own path swept by the cut, ``CoverageMeter``), and with ``--run`` the whole mission
streamed offline (``mower-sim run --stream``): the tracked coverage, whether every band held,
the largest error after settling, and what it falls short of (``shortfalls``: the command exits
1 if any angle does). The angles run in ``--workers`` processes. The plan's own
coverage sweeps the whole plan: seconds for the example lawn, about a minute for the hectare
(``--no-coverage`` leaves it out).
"""

from __future__ import annotations

import math
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np


def plan_coverage(plan: Any, cutting_width: float, robot_width: float) -> dict[str, Any]:
    """The coverage figures of a plan's own path (sampled every 5 cm, a few hundred segments
    at a time), as a run that tracked it exactly would get."""
    from mower_control.paths.references import sample_segments
    from mower_sim.offline.coverage import CoverageMeter
    meter = CoverageMeter(plan, cutting_width, robot_width)
    segments = plan.path.segments
    t0 = 0.0
    for at in range(0, len(segments), 256):
        xy = sample_segments(segments[at:at + 256], 0.05)
        meter.update(t0 + 0.01 * np.arange(len(xy)), xy[:, 0], xy[:, 1])
        t0 += 0.01 * len(xy)
    return meter.result()[0]


def one_angle(scenario: str, profile: str, params: list[str], sets: list[str], angle: float,
              run: bool, coverage: bool = True) -> dict[str, Any]:
    from mower_control.paths.lawn import plan_lawn
    from mower_sim.config.files import load_config
    from mower_sim.offline.scenarios import run_streaming
    sets = [*sets, 'trajectory_publisher.lawn.auto_stripe_angle=false',
            f'trajectory_publisher.lawn.stripe_angle={angle!r}']
    config = load_config(scenario, profile, params, sets)
    trajectory = config.build('trajectory_publisher')
    lawn = trajectory.lawn
    row: dict[str, Any] = {'angle_rad': angle}
    try:
        plan = plan_lawn(lawn, 0.5 * trajectory.track_width)
    except Exception as err:            # a refused angle is a row of the table, not a crash
        row['refused'] = str(err)
        return row
    row.update({'mission_time_s': plan.path.duration,
                'unplanned_headland_rings': len(plan.unplanned_rings),
                'opened_headland_rings': len(plan.opened_rings)})
    if coverage:
        planned = plan_coverage(plan, lawn.cutting_width, lawn.robot_width)
        row['planned_covered_fraction'] = planned['covered_fraction']
    if run:
        summary = run_streaming(scenario, profile, config)
        cov = summary['coverage']
        row.update({'covered_fraction': cov['covered_fraction'],
                    'mission_complete': cov['mission_complete'],
                    'in_band_until_end': summary['in_band_until_end'],
                    'max_abs_error_after_settle': max(
                        v for v in summary['max_abs_error_after_settle'].values()
                        if v is not None) if summary['in_band_until_end'] else None,
                    'centre_in_free_space_fraction': cov['centre_in_free_space_fraction']})
    return row


def shortfalls(row: dict[str, Any]) -> list[str]:
    """What a row falls short of: a plan at every angle, and a run of it (``--run``) that
    completes the mission holding every band, its centre always in the free space, covering
    ``MIN_COVERED_FRACTION`` of the area the blade can reach."""
    from mower_sim.offline.bands import MIN_COVERED_FRACTION
    if 'refused' in row:
        return ['no plan']
    if 'covered_fraction' not in row:
        return []
    out = []
    if not row['mission_complete']:
        out.append('mission not complete')
    if not row['in_band_until_end']:
        out.append('a band not held')
    if row['centre_in_free_space_fraction'] < 1.0:
        out.append('the centre left the free space')
    if row['covered_fraction'] < MIN_COVERED_FRACTION:
        out.append(f'covered {100 * row["covered_fraction"]:.2f} % < '
                   f'{100 * MIN_COVERED_FRACTION:.0f} %')
    return out


def sweep(scenario: str, profile: str = 'realizable', params: list[str] | None = None,
          sets: list[str] | None = None, steps: int = 12, run: bool = False,
          workers: int = 2, coverage: bool = True) -> list[dict[str, Any]]:
    """One row per angle (see the module's docstring), in angle order."""
    angles = [k * math.pi / steps for k in range(steps)]
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futures = [pool.submit(one_angle, scenario, profile, list(params or []),
                               list(sets or []), a, run, coverage) for a in angles]
        return [f.result() for f in futures]


def sweep_table(rows: list[dict[str, Any]]) -> str:
    """The rows as a table, one angle per line."""
    columns = ('angle_rad', 'mission_time_s', 'planned_covered_fraction', 'covered_fraction',
               'in_band_until_end', 'max_abs_error_after_settle', 'refused')
    present = [c for c in columns if any(c in r for r in rows)]
    lines = ['  '.join(f'{c:>26}' for c in present) + '  short of']
    for r in rows:
        cells = []
        for c in present:
            v = r.get(c, '')
            cells.append(f'{v:>26.5g}' if isinstance(v, float) else f'{str(v)[:26]:>26}')
        lines.append('  '.join(cells) + '  ' + ('; '.join(shortfalls(r)) or '-'))
    return '\n'.join(lines)
