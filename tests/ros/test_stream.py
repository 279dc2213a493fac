"""mower-launch --stream: the monitor scores chunk by chunk in the memory of a chunk, with the
metrics of the offline streamed run (mower-sim run --stream), writes --traces as it goes and
draws --plot from what it gathered."""

import json

import numpy as np

from mower_sim.config.files import flatten, load_config
from mower_sim.graph.run_report import STREAM_CHUNK_NS
from mower_sim.studies.monitor_bench import differences
from mower_sim.offline.scenarios import run_streaming, run_streaming_figure
from mower_sim.reports.scenario_report import plot_streamed

from helpers import launch
from test_figures import below_title


def test_a_streamed_graph_run_scores_as_the_offline_streamed_run_holding_one_chunk(tmp_path):
    duration = 60.0
    summary, _, _ = launch(tmp_path, '--scenario', 'circle', '--duration', str(duration),
                           '--stream', '--plot', str(tmp_path / 'launch.png'))
    config = load_config('circle', sets=[f'mower_sim.duration={duration}'])
    offline = run_streaming('circle', 'realizable', config)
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
    # --plot, gathered chunk by chunk as mower-sim run --stream --plot gathers it: the same
    # figure, pixel for pixel below the title.
    _, figure, path = run_streaming_figure('circle', 'realizable', config)
    plot_streamed(figure, path, config, tmp_path / 'sim.png', 'circle')
    assert np.array_equal(below_title(tmp_path / 'launch.png'), below_title(tmp_path / 'sim.png'))
