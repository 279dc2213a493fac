"""``mower-sim bench-graph``: the node graph's speed, latency and memory, on real processes.

Everything is measured in one run, so the figures compare with each other on any machine:

- **floor**: the wheel loop's processes and messages with no control work and no observers
  (``mower_sim.nodes.floor``): plant -> two motor controllers -> plant, one ``joint_states``
  and two voltages per step; the best the lockstep loop could do here;
- **lockstep** steps per second of the 1 kHz loop on the 20 s circle, per layout
  (``processes``: one process per node, ``wheels``: the wheel loop in one process, ``all``:
  one process), each also as a fraction of the floor;
- **realtime** encoder-to-voltage latency (the plant's wall time from publishing an encoder
  sample to having both voltages answering it) per layout, with and without a slow observer
  (``mower_sim.nodes.slow_observer``: 50 ms per message, reliable keep-all, on
  ``left_wheel/controller_state``, ``tracking_error`` and ``joint_states``), and under
  ``taskset -c 0`` (everything on one core: a machine about twice as slow);
- **memory**: peak resident memory of each node process and of the launcher;
- **live view**: lockstep steps per second of the composed layout served with ``--live`` to
  a Foxglove client that subscribes to every channel and never reads (the SDK drops what it
  cannot send), as a fraction of the same run without ``--live``;
- the whole detour **offline** (``mower-sim bench``'s real-time factor), the yardstick of the
  composed layout;
- Fast DDS shared-memory files left in /dev/shm by the runs (should be none).
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from mower_sim.graph.shm import fastdds_files

LAYOUT_KEYS = {'processes': 'multiprocess', 'all': 'composed', 'wheels': 'wheels'}
LATENCY = re.compile(r'latency: median (\d+) us, p99 (\d+) us, max (\d+) us over (\d+)')
SLOW_TOPICS = ('left_wheel/controller_state', 'tracking_error', 'joint_states')


def _command(*args: str) -> tuple[list[str], Path]:
    """``mower-launch ARGS`` writing its JSON and logs into a new folder; (argv, folder)."""
    out = Path(tempfile.mkdtemp(prefix='mower-bench-'))
    return [sys.executable, '-m', 'mower_sim.graph.launcher', '--no-progress', '--json',
            str(out / 'run.json'), '--log-dir', str(out / 'logs'), *args], out


def _launch(*args: str, prefix: tuple[str, ...] = ()) -> tuple[dict, Path]:
    cmd, out = _command(*args)
    proc = subprocess.run([*prefix, *cmd], capture_output=True, text=True)
    if not (out / 'run.json').exists():
        raise RuntimeError(f'mower-launch {" ".join(args)} failed:\n{proc.stderr}')
    return json.loads((out / 'run.json').read_text()), out / 'logs'


def _latency(logs: Path) -> dict[str, float]:
    for log in logs.glob('*.log'):
        m = LATENCY.search(log.read_text())
        if m:
            return {'median_us': float(m.group(1)), 'p99_us': float(m.group(2)),
                    'max_us': float(m.group(3)), 'samples': int(m.group(4))}
    return {}


def floor_steps_per_s(steps: int = 20_000) -> float:
    """Lockstep steps per second of the floor topology (three processes)."""
    module = [sys.executable, '-m', 'mower_sim.nodes.floor']
    echoes = [subprocess.Popen(module + ['echo', '--wheel', w], stdout=subprocess.DEVNULL,
                               stderr=subprocess.DEVNULL) for w in ('left', 'right')]
    try:
        plant = subprocess.run(module + ['plant', '--steps', str(steps)], capture_output=True,
                               text=True, timeout=600)
    finally:
        for p in echoes:
            p.send_signal(signal.SIGINT)
        for p in echoes:
            p.wait(30)
    m = re.search(r'floor: \d+ steps in [\d.]+ s: (\d+) steps/s', plant.stdout)
    if not m:
        raise RuntimeError(f'floor benchmark failed:\n{plant.stdout}\n{plant.stderr}')
    return float(m.group(1))


def _launch_with_stalled_client(*args: str) -> dict:
    """``mower-launch --live 0 ARGS`` with a Foxglove client that subscribes to every channel
    the view advertises and then never reads; the run's summary."""
    import json as _json
    from websockets.sync.client import connect
    from websockets.typing import Subprotocol
    cmd, out = _command('--live', '0', *args)
    proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True)
    assert proc.stderr is not None
    lines = []
    for line in proc.stderr:
        lines.append(line)
        m = re.search(r'live view on ws://([\d.]+):(\d+)', line)
        if m:
            break
    else:
        proc.wait()
        raise RuntimeError('mower-launch --live did not serve:\n' + ''.join(lines))
    url = f'ws://{m.group(1)}:{m.group(2)}'
    with connect(url, subprotocols=[Subprotocol('foxglove.sdk.v1')]) as ws:
        channels: list[int] = []
        while not channels:
            msg = _json.loads(ws.recv(timeout=30))
            if msg.get('op') == 'advertise':
                channels = [c['id'] for c in msg['channels']]
        ws.send(_json.dumps({'op': 'subscribe', 'subscriptions': [
            {'id': k, 'channelId': c} for k, c in enumerate(channels)]}))
        rest = proc.stderr.read()          # the client reads nothing until the run is over
        proc.wait()
    if not (out / 'run.json').exists():
        raise RuntimeError(f'mower-launch --live {" ".join(args)} failed:\n{rest}')
    return _json.loads((out / 'run.json').read_text())


class SlowObserver:
    """The slow observer process, for the duration of a ``with`` block."""

    def __enter__(self) -> 'SlowObserver':
        self.proc = subprocess.Popen(
            [sys.executable, '-m', 'mower_sim.nodes.slow_observer', '--qos', 'keep_all',
             *SLOW_TOPICS], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(2.0)         # discovery; a late match only shortens its observation
        return self

    def __exit__(self, *exc: object) -> None:
        self.proc.send_signal(signal.SIGINT)
        self.proc.wait(30)


def live_view_figures(duration: float = 20.0, repeats: int = 3) -> dict:
    """The composed layout's lockstep circle without ``--live`` and with it and a stalled
    client, ``repeats`` times each, alternating (the machine's speed drifts): steps per second
    of each run, the live runs' median as a fraction of the others', and the view's counts."""
    import statistics
    args = ('--scenario', 'circle', '--duration', str(duration), '--layout', 'all')
    plain, live, counts = [], [], {}
    for _ in range(repeats):
        plain.append(_launch(*args)[0]['graph']['real_time_factor'] * 1000.0)
        summary = _launch_with_stalled_client(*args)
        live.append(summary['graph']['real_time_factor'] * 1000.0)
        counts = summary['graph']['live']
    return {'live_without_steps_per_s': plain, 'live_stalled_client_steps_per_s': live,
            'live_stalled_client_fraction': statistics.median(live) / statistics.median(plain),
            'live_view': counts}


def run_graph_bench(duration: float = 20.0, realtime: float = 10.0) -> dict:
    """All figures of ``mower-sim bench-graph`` (see the module's docstring)."""
    from mower_sim.studies.bench import whole_detour
    before = fastdds_files()
    out: dict = {'cpus': os.cpu_count(), 'machine': os.uname().machine}
    out['floor_steps_per_s'] = floor_steps_per_s()
    for layout, key in LAYOUT_KEYS.items():
        summary, _ = _launch('--scenario', 'circle', '--duration', str(duration),
                             '--layout', layout)
        g = summary['graph']
        out[f'{key}_steps_per_s'] = g['real_time_factor'] * 1000.0
        out[f'{key}_fraction_of_floor'] = out[f'{key}_steps_per_s'] / out['floor_steps_per_s']
        out[f'{key}_wall_s_incl_startup'] = g['wall_time_s']
        if layout == 'processes':
            out['node_rss_MB'] = g['node_rss_MB']
            out['launcher_rss_MB'] = g['launcher_rss_MB']
        else:
            out[f'{key}_process_rss_MB'] = g['node_rss_MB']
    out.update(live_view_figures(duration))
    for label, prefix, slow in (('realtime_p99_us', (), False),
                                ('realtime_p99_us_with_slow_observer', (), True),
                                ('realtime_p99_us_taskset_c0', ('taskset', '-c', '0'), False)):
        out[label] = {}
        out[label.replace('p99_us', 'latency')] = {}
        for layout, key in LAYOUT_KEYS.items():
            args = ('--scenario', 'circle', '--pacing', 'realtime', '--duration',
                    str(realtime), '--layout', layout)
            if slow:
                with SlowObserver():
                    summary, logs = _launch(*args, prefix=prefix)
            else:
                summary, logs = _launch(*args, prefix=prefix)
            lat = _latency(logs)
            out[label][key] = lat.get('p99_us')
            rt = summary['graph'].get('realtime', {})
            out[label.replace('p99_us', 'latency')][key] = {
                **lat, 'keeping_up': rt.get('keeping_up'),
                'answered_fraction': rt.get('answered_fraction'),
                'settle_time_s': summary.get('settle_time_s')}
    out.update({f'offline_{k}': v for k, v in whole_detour().items()})
    out['offline_real_time_factor'] = out.pop('offline_detour_real_time_factor')
    out['composed_fraction_of_offline'] = (out['composed_steps_per_s'] / 1000.0
                                           / out['offline_real_time_factor'])
    out['dev_shm_fastdds_segments_left'] = len(fastdds_files() - before)
    return out
