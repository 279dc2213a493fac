"""mower-launch --stream: the monitor scores chunk by chunk in the memory of a chunk, with the
metrics of the offline streamed run (mower-sim run --stream), and writes --traces as it goes."""

import json

import numpy as np

from mower_sim.config.files import flatten, load_config
from mower_sim.graph.run_report import STREAM_CHUNK_NS
from mower_sim.studies.monitor_bench import differences
from mower_sim.offline.scenarios import run_streaming

from helpers import launch


def test_a_streamed_graph_run_scores_as_the_offline_streamed_run_holding_one_chunk(tmp_path):
    duration = 60.0
    summary, _, _ = launch(tmp_path, '--scenario', 'circle', '--duration', str(duration),
                           '--stream')
    offline = run_streaming('circle', 'realizable', load_config(
        'circle', sets=[f'mower_sim.duration={duration}']))
    graph = summary.pop('graph')
    assert set(flatten(summary)) == set(flatten(offline))
    assert differences(summary, offline) == []
    # The monitor held at most a chunk and the lockstep lag of both streams, never the run:
    # 60 s of 1 kHz samples of two wheels and 100 Hz tracking are 126,000 rows.
    chunk_rows = STREAM_CHUNK_NS * 1e-9 * (2 * 1000 + 100)
    assert graph['monitor_rows_held_max'] <= 1.2 * chunk_rows, graph['monitor_rows_held_max']
    assert graph['complete'] and graph['missing_motor_samples'] == 0
    # --traces, written chunk by chunk, holds the whole run.
    traces = dict(np.load(tmp_path / 'run.npz'))
    assert len(traces['t']) == 60000 and len(traces['t_kin']) == 6000
    assert np.all(np.diff(traces['t']) > 0)
    assert json.loads((tmp_path / 'run.json').read_text())['streamed'] is True
