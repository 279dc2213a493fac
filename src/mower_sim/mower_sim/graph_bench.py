"""``mower-sim bench-graph``: the node graph's speed and latency, measured on real processes.

- lockstep, five processes, and composed (one process): steps per second of the 1 kHz motor
  loop and the real-time factor, on the 20 s circle;
- realtime: encoder-to-voltage latency (the plant's wall time from publishing an encoder
  sample to having both voltages answering it), median and p99;
- Fast DDS shared-memory segments left in /dev/shm by the runs (should be none).
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

from mower_sim.shm import fastdds_files


def _launch(*args: str) -> tuple[dict, Path]:
    out = Path(tempfile.mkdtemp(prefix='mower-bench-'))
    cmd = [sys.executable, '-m', 'mower_sim.launcher', '--no-progress', '--json',
           str(out / 'run.json'), '--log-dir', str(out / 'logs'), *args]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f'mower-launch {" ".join(args)} failed:\n{proc.stderr}')
    return json.loads((out / 'run.json').read_text()), out / 'logs'


def run_graph_bench(duration: float = 20.0, realtime: float = 10.0) -> dict[str, float]:
    """All figures of ``mower-sim bench-graph``."""
    before = fastdds_files()
    out: dict[str, float] = {'cpus': os.cpu_count()}
    for label, extra in (('multiprocess', []), ('composed', ['--compose'])):
        summary, _ = _launch('--scenario', 'circle', '--duration', str(duration), *extra)
        g = summary['graph']
        out[f'{label}_steps_per_s'] = g['real_time_factor'] * 1000.0
        out[f'{label}_real_time_factor'] = g['real_time_factor']
        out[f'{label}_wall_s_incl_startup'] = g['wall_time_s']
    for label, extra, log in (('multiprocess', [], 'sim_plant.log'),
                              ('composed', ['--compose'], 'mower_graph.log')):
        _, logs = _launch('--scenario', 'circle', '--pacing', 'realtime', '--duration',
                          str(realtime), *extra)
        text = (logs / log).read_text()
        m = re.search(r'latency: median (\d+) us, p99 (\d+) us, max (\d+) us over (\d+)',
                      text)
        if m:
            out[f'{label}_realtime_latency_median_us'] = float(m.group(1))
            out[f'{label}_realtime_latency_p99_us'] = float(m.group(2))
            out[f'{label}_realtime_latency_max_us'] = float(m.group(3))
            out[f'{label}_realtime_latency_samples'] = int(m.group(4))
    out['dev_shm_fastdds_segments_left'] = len(fastdds_files() - before)
    return out
