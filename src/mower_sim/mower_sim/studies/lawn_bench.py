"""``mower-sim bench-lawn``: planning time of a hectare, and what an hour of mowing costs.

- **Planning**: ``lawn.plan_lawn`` on ``config/scenarios/lawn_hectare.yaml`` (100 m x 100 m,
  ten keep-out zones), three times from an empty cache, in this process.
- **Missions**: the same lawn streamed (``mower-sim run --stream``) for ``--minutes`` and for
  six times as long, each in its own process: wall time, real-time factor and the process's
  peak resident memory. A memory that does not grow with the mission's length is the same
  for both (the ratio is printed).
- **The figure of the long mission**: the same run with ``--plot`` (``--stream --plot``
  gathers the figure chunk by chunk): its peak memory against the run without it.
- **The coverage meter** late in a mission against its start (``meter_cost``): a cost that
  does not grow with the area mown so far gives a ratio near 1.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

SCENARIO = 'lawn_hectare'


def planning_time(repeats: int = 3) -> dict[str, Any]:
    from mower_control.paths.lawn import plan_lawn
    from mower_sim.config.files import load_config
    trajectory = load_config(SCENARIO).build('trajectory_publisher')
    times = []
    for _ in range(repeats):
        plan_lawn.cache_clear()
        t0 = time.perf_counter()
        plan = plan_lawn(trajectory.lawn, 0.5 * trajectory.track_width)
        times.append(time.perf_counter() - t0)
    return {'planning_time_s': min(times), 'planning_time_max_s': max(times),
            'lawn_area_m2': plan.lawn.area, 'keep_out_zones': len(plan.keep_outs),
            'cells': plan.cell_count, 'plan_length_m': plan.path.length,
            'plan_duration_h': plan.path.duration / 3600.0, 'segments': len(plan.path.segments)}


def mission(seconds: float, plot: bool = False) -> dict[str, Any]:
    """One streamed mission of ``seconds`` simulated, in a child process (with ``plot``, its
    figures drawn too)."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / 'run.json'
        cmd = [sys.executable, '-m', 'mower_sim.cli', 'run', SCENARIO, '--stream', '--set',
               f'mower_sim.duration={seconds}', '--json', str(out)]
        if plot:
            cmd += ['--plot', str(Path(tmp) / 'run.png')]
        t0 = time.perf_counter()
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - t0
        err = proc.stderr.read().decode() if proc.stderr else ''
        if status != 0:
            raise RuntimeError(f'{" ".join(cmd)} failed: {err}')
        summary = json.loads(out.read_text())
        if plot and not (Path(tmp) / 'run_coverage.png').exists():
            raise RuntimeError(f'{" ".join(cmd)} drew no coverage figure')
    return {'simulated_s': seconds, 'wall_s': wall, 'real_time_factor': seconds / wall,
            'peak_rss_MB': usage.ru_maxrss / 1024.0,
            'covered_fraction_so_far': summary['coverage']['covered_fraction'],
            'in_band_until_end': summary['in_band_until_end']}


def meter_cost(late_h: float = 18.0, window_h: float = 2.0) -> dict[str, Any]:
    """What the coverage meter costs for ``window_h`` of the hectare's mission at its start
    and after ``late_h`` hours of it: the plan's own path fed to a ``CoverageMeter`` as a
    run's tracked path, one point per 2 cm (the spacing the meter thins a path to), in blocks
    of a run's 10 s, in this process. A meter whose cost grows with the area mown so far
    shows a ratio well above 1: one growing polygon, fed a run's 100 Hz samples, took 11.6
    times as long for 2000 s of the mission after 18 h as at its start."""
    import numpy as np
    from mower_control.paths.lawn import plan_lawn
    from mower_control.paths.references import sample_segments
    from mower_sim.config.files import load_config
    from mower_sim.offline.coverage import SWEEP_SPACING, CoverageMeter
    config = load_config(SCENARIO)
    trajectory = config.build('trajectory_publisher')
    rate = config.build('sim_plant').kinematic_rate               # [Hz]
    lawn = trajectory.lawn
    plan = plan_lawn(lawn, 0.5 * trajectory.track_width)
    meter = CoverageMeter(plan, lawn.cutting_width, lawn.robot_width)
    dt = SWEEP_SPACING / lawn.line_speed             # s between points, at the line speed
    # A run's block is BLOCK samples of the kinematic rate (10 s); as many seconds of points
    # 2 cm apart make the same strips.
    meter.BLOCK = max(1, round(meter.BLOCK / rate / dt))
    windows = {'early': (0.0, window_h * 3600.0),
               'late': (late_h * 3600.0, (late_h + window_h) * 3600.0)}
    spent = dict.fromkeys(windows, 0.0)
    t0 = 0.0
    segments = plan.path.segments
    for at in range(0, len(segments), 16):
        xy = sample_segments(segments[at:at + 16], SWEEP_SPACING)
        t = t0 + dt * np.arange(len(xy))
        start = time.perf_counter()
        meter.update(t, xy[:, 0], xy[:, 1])
        took = time.perf_counter() - start
        for name, (begin, end) in windows.items():
            if begin <= t0 < end:
                spent[name] += took
        t0 = float(t[-1]) + dt
        if t0 >= windows['late'][1]:
            break
    return {'coverage_meter.early_s': spent['early'], 'coverage_meter.late_s': spent['late'],
            'coverage_meter.late_over_early': spent['late'] / spent['early']}


def run_lawn_bench(minutes: float = 10.0) -> dict[str, Any]:
    figures: dict[str, Any] = {'machine': f'{os.cpu_count()} cores, {sys.platform}'}
    figures.update(planning_time())
    figures.update(meter_cost())
    short, long = mission(60.0 * minutes), mission(360.0 * minutes)
    drawn = mission(360.0 * minutes, plot=True)
    for name, run in (('short', short), ('long', long), ('long_plot', drawn)):
        for key, value in run.items():
            figures[f'{name}.{key}'] = value
    figures['peak_rss_long_over_short'] = long['peak_rss_MB'] / short['peak_rss_MB']
    figures['peak_rss_plot_over_no_plot'] = drawn['peak_rss_MB'] / long['peak_rss_MB']
    return figures
