"""``mower-sim bench-monitor``: the launcher's memory over a long lockstep lawn mission.

Runs ``mower-launch --stream`` on the hectare lawn (``config/scenarios/lawn_hectare.yaml``)
for a short and a long simulated time, and prints each run's peak memory of the launcher
(its monitor included), their ratio, the wall time, and whether each run's metrics equal the
offline streamed run's of the same duration (``mower-sim run --stream``).
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

SCENARIO = 'lawn_hectare'


def differences(graph: dict[str, Any], offline: dict[str, Any]) -> list[str]:
    """The metrics of ``offline`` that ``graph`` does not equal (floats to 1e-9 relative:
    a streamed score sums in a different order when it is cut into other chunks)."""
    from mower_sim.config.files import flatten
    ours, theirs = flatten(graph), flatten(offline)
    out = []
    for key, value in theirs.items():
        mine = ours.get(key)
        if isinstance(value, float) and isinstance(mine, float):
            if abs(mine - value) > 1e-9 * max(1.0, abs(value)):
                out.append(key)
        elif mine != value:
            out.append(key)
    return out


def run_monitor_bench(minutes: float, hours: float) -> dict[str, Any]:
    from mower_sim.config.files import load_config
    from mower_sim.offline.scenarios import run_streaming
    figures: dict[str, Any] = {}
    for label, duration in (('short', minutes * 60.0), ('long', hours * 3600.0)):
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / 'run.json'
            done = subprocess.run([sys.executable, '-m', 'mower_sim.graph.launcher',
                                   '--no-progress', '--scenario', SCENARIO,
                                   '--duration', str(duration), '--stream', '--json', str(out)],
                                  capture_output=True, text=True)
            if done.returncode != 0:
                raise RuntimeError(f'mower-launch ({label}) exited {done.returncode}:\n'
                                   f'{done.stderr[-2000:]}')
            summary = json.loads(out.read_text())
        graph = summary.pop('graph')
        offline = run_streaming(SCENARIO, 'realizable', load_config(
            SCENARIO, sets=[f'mower_sim.duration={duration}']))
        figures[f'{label}_simulated_s'] = duration
        figures[f'{label}_wall_s'] = graph['wall_time_s']
        figures[f'{label}_launcher_peak_rss_MB'] = graph['launcher_rss_MB']
        figures[f'{label}_monitor_rows_held_max'] = graph['monitor_rows_held_max']
        figures[f'{label}_metrics_equal_offline'] = not differences(summary, offline)
        figures[f'{label}_covered_fraction'] = summary.get('coverage', {}).get(
            'covered_fraction')
    figures['peak_rss_ratio_long_to_short'] = (figures['long_launcher_peak_rss_MB']
                                               / figures['short_launcher_peak_rss_MB'])
    return figures
