"""Realtime pacing: the graph on the wall clock.

What realtime mode guarantees at any machine speed: the newest inputs are used, late and
unanswered samples and sim-time slip are counted and reported (``/diagnostics``, the JSON,
the table and the exit status 3 when the run could not keep up), and nothing crashes. What it
can hold depends on the layout and the machine: with the wheel loop in one process
(``--layout wheels``) the 1 kHz loop never crosses a process boundary, so it answers every
sample and tracks the circle within its bands wherever the machine keeps up. Whether it keeps up
is a benchmark's figure (``mower-sim bench-graph``), not a test's.
"""

import json

import numpy as np

from helpers import launch


def circle_bands_hold(traces, converged: bool = True) -> None:
    """The circle's bands; ``converged``: it ran 5 s (from the first sample), so also the
    bands of its last 0.5 s."""
    t = traces['t_kin']
    # Band: the circle starts 1 m off the path (y). The errors never exceed that start
    # offset, the voltage never the battery, and in the last 0.5 s x is within 5 cm, theta
    # within 0.35 rad and y has closed at least half of its initial metre.
    assert np.abs(traces['x_error']).max() <= 1.0
    assert np.abs(traces['y_error']).max() <= 1.0 + 1e-9
    assert np.abs(traces['heading_error']).max() <= np.pi
    assert np.abs(traces['voltage_left']).max() <= 24.0
    assert np.abs(traces['voltage_right']).max() <= 24.0
    if not converged:
        return
    assert t[-1] >= 4.5
    last = t >= t[-1] - 0.5
    assert np.abs(traces['x_error'][last]).max() <= 0.05
    assert np.abs(traces['y_error'][last]).max() <= 0.5
    assert np.abs(traces['heading_error'][last]).max() <= 0.35


def test_realtime_with_the_wheel_loop_in_one_process_keeps_the_circle_in_its_bands(tmp_path):
    # Whether the machine keeps up with the wall clock is a benchmark's figure
    # (``mower-sim bench-graph``), not this test's: on a busy machine the plant may let sim time
    # slip, and the run must then say so (a note, exit 0). The wheel loop answers every sample
    # and the voltages and errors stay bounded either way; where the run kept up (or slipped
    # so little that it still covered 4.5 s of the circle) it has converged into its bands.
    _, _, run = launch(tmp_path, '--scenario', 'circle', '--pacing', 'realtime',
                       '--duration', '5', '--layout', 'wheels', check=False)
    assert run.returncode in (0, 3), run.stdout + run.stderr
    summary = json.loads((tmp_path / 'run.json').read_text())
    rt = summary['graph']['realtime']
    assert summary['graph']['pacing'] == 'realtime'
    assert rt['answered_fraction'] >= 0.95, rt
    if run.returncode == 3:
        assert rt['keeping_up'] == 'no' and 'did not keep up' in run.stderr, run.stderr
    else:
        assert rt['keeping_up'] == 'yes' and summary['graph']['complete']
    if rt['slip_fraction'] > 0.05:
        assert run.stderr.count('note: sim time slipped') == 1 and 'stand' in run.stderr
    traces = dict(np.load(tmp_path / 'run.npz'))
    circle_bands_hold(traces, converged=run.returncode == 0 or traces['t_kin'][-1] >= 4.5)


def test_realtime_in_one_process_per_node_says_whether_it_kept_up(tmp_path):
    # Five processes on a slow machine may not keep up; the run must say so, not crash.
    _, _, run = launch(tmp_path, '--scenario', 'circle', '--pacing', 'realtime',
                       '--duration', '5', '--layout', 'processes', check=False)
    assert run.returncode in (0, 3), run.stderr
    summary = json.loads((tmp_path / 'run.json').read_text())
    graph = summary['graph']
    rt = graph['realtime']
    # Up to the plant's last report (diagnostics come once a second, later on a busy machine),
    # each 1 ms period of wall time was published or counted as slipped; at most 10 periods
    # behind are caught up without slipping, and the report may find the 1 kHz thread some
    # way into a period. On a slow machine much of it may slip; the run must say so, below.
    assert rt['wall_time_s'] >= 3.0
    periods = rt['samples_published'] + 1000.0 * rt['sim_time_slip_s']
    assert periods >= 1000.0 * rt['wall_time_s'] - 50, rt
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
