"""Realtime pacing: the graph on the wall clock.

What realtime mode guarantees at any machine speed: the newest inputs are used, late and
unanswered samples and sim-time slip are counted and reported (``/diagnostics``, the JSON,
the table and the exit status 3 when the run could not keep up), and nothing crashes. What it
can hold depends on the layout: with the wheel loop in one process (``--layout wheels``) the
1 kHz loop never crosses a process boundary, and the circle is tracked within its bands even
on one core.
"""

import json

import numpy as np

from helpers import launch


def circle_bands_hold(traces) -> None:
    t = traces['t_kin']
    assert t[-1] >= 4.5                           # it ran (from the first sample) 5 s
    # Band: the circle starts 1 m off the path (y). The errors never exceed that start
    # offset, the voltage never the battery, and in the last 0.5 s x is within 5 cm, theta
    # within 0.35 rad and y has closed at least half of its initial metre.
    assert np.abs(traces['x_error']).max() <= 1.0
    assert np.abs(traces['y_error']).max() <= 1.0 + 1e-9
    assert np.abs(traces['heading_error']).max() <= np.pi
    last = t >= t[-1] - 0.5
    assert np.abs(traces['x_error'][last]).max() <= 0.05
    assert np.abs(traces['y_error'][last]).max() <= 0.5
    assert np.abs(traces['heading_error'][last]).max() <= 0.35
    assert np.abs(traces['voltage_left']).max() <= 24.0
    assert np.abs(traces['voltage_right']).max() <= 24.0


def test_realtime_with_the_wheel_loop_in_one_process_keeps_the_circle_in_its_bands(tmp_path):
    summary, traces, _ = launch(tmp_path, '--scenario', 'circle', '--pacing', 'realtime',
                                '--duration', '5', '--layout', 'wheels')
    rt = summary['graph']['realtime']
    assert summary['graph']['pacing'] == 'realtime' and rt['keeping_up'] == 'yes'
    assert rt['answered_fraction'] >= 0.95 and summary['graph']['complete']
    circle_bands_hold(traces)


def test_realtime_in_one_process_per_node_says_whether_it_kept_up(tmp_path):
    # Five processes on a slow machine may not keep up; the run must say so, not crash.
    _, _, run = launch(tmp_path, '--scenario', 'circle', '--pacing', 'realtime',
                       '--duration', '5', '--layout', 'processes', check=False)
    assert run.returncode in (0, 3), run.stderr
    summary = json.loads((tmp_path / 'run.json').read_text())
    graph = summary['graph']
    rt = graph['realtime']
    # The plant ran the whole 5 s: each 1 ms period was published or counted as slipped
    # (on a slow machine much of it may slip; the run must say so, below).
    assert rt['samples_published'] + 1000.0 * rt['sim_time_slip_s'] >= 4000
    assert rt['samples_answered'] <= rt['samples_published']
    assert 0.0 <= rt['slip_fraction'] and rt['latency_p50_us'] > 0
    if run.returncode == 3:
        assert not graph['complete'] and 'mower-launch: error:' in run.stderr
        assert rt['keeping_up'] == 'no' or graph['observed_fraction'] < 0.95
    else:
        assert graph['complete'] and rt['keeping_up'] == 'yes'
    traces = dict(np.load(tmp_path / 'run.npz'))
    for wheel in ('left', 'right'):
        v = traces[f'voltage_{wheel}']
        assert np.all(np.isfinite(v)) and np.abs(v).max() <= 24.0
