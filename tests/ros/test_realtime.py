"""Realtime pacing: the graph on the wall clock.

What realtime mode guarantees at any machine speed: the newest inputs are used, late and
unanswered samples and sim-time slip are counted and reported (``/diagnostics``, the JSON,
the table and the exit status 3 when the run could not keep up), nothing crashes, and the
robot tracks the circle as the offline simulator does at the same time of the run (a
controller on the wall clock answers the samples it can, each with the newest input). How much
of the wall clock a run keeps up with is a benchmark's figure (``mower-sim bench-graph``), not
a test's: these tests hold on a slow or busy machine.
"""

import json

import numpy as np
import pytest

from helpers import DURATION, follows_the_offline_circle, launch


@pytest.mark.parametrize('layout', ['wheels', 'processes'])
def test_a_realtime_run_tracks_the_circle_as_offline_and_says_whether_it_kept_up(
        tmp_path, offline_circle, layout):
    # With the wheel loop in one process (wheels) the 1 kHz loop never crosses a process
    # boundary; with a process per node (processes) a slow machine leaves samples unanswered.
    # Either way the run says whether it kept up (exit 3 and why, if not), and tracks.
    _, _, run = launch(tmp_path, '--scenario', 'circle', '--pacing', 'realtime',
                       '--duration', str(DURATION), '--layout', layout, check=False)
    assert run.returncode in (0, 3), run.stdout + run.stderr
    summary = json.loads((tmp_path / 'run.json').read_text())
    graph = summary['graph']
    rt = graph['realtime']
    assert graph['pacing'] == 'realtime'
    if run.returncode == 3:
        assert not graph['complete'] and 'mower-launch: error:' in run.stderr
        assert (rt['keeping_up'] == 'no' and 'did not keep up' in run.stderr) or \
            graph['observed_fraction'] < 0.95, run.stderr
    else:
        assert graph['complete'] and rt['keeping_up'] == 'yes'
    if rt['slip_fraction'] > 0.05:
        assert run.stderr.count('note: sim time slipped') == 1 and 'stand' in run.stderr
    # Up to the plant's last report (diagnostics come once a second, later on a busy machine),
    # each 1 ms period of wall time was published or counted as slipped; at most 10 periods
    # behind are caught up without slipping, and the report may find the 1 kHz thread some
    # way into a period.
    assert rt['wall_time_s'] >= 3.0
    periods = rt['samples_published'] + 1000.0 * rt['sim_time_slip_s']
    assert periods >= 1000.0 * rt['wall_time_s'] - 50, rt
    assert 0 < rt['samples_answered'] <= rt['samples_published']
    assert rt['latency_p50_us'] > 0
    traces = dict(np.load(tmp_path / 'run.npz'))
    # The clock started once the control path was wired: both wheels hold the kinematic
    # controller's setpoint soon after its first tick (0.47 s late before the start waited
    # for the wiring, tests/ros/test_start_wiring.py; 2-9 ms measured since, idle).
    for wheel in ('left', 'right'):
        heard = traces['t'][np.argmax(traces[f'setpoint_{wheel}'] != 0.0)]
        assert heard <= traces['t_kin'][0] + 0.2, (wheel, heard, traces['t_kin'][0])
    follows_the_offline_circle(traces, offline_circle.tracking)
