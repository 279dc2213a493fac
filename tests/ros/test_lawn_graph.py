"""The L-shaped lawn through the lockstep node graph: bit for bit the offline simulator, in the
free space, and its bag reports the run's coverage figures."""

import json
import subprocess
import sys

import numpy as np
import shapely

from mower_sim.config.files import load_config
from mower_sim.reports.scenario_report import to_jsonable
from mower_sim.offline.scenarios import lawn_coverage, run_scenario

from helpers import launch

# 30 s: the start, the first passes and omega turns (the whole mission is an hour of
# simulated time: offline in tests/sim/test_lawn_mission.py).
DURATION = ['--set', 'mower_sim.duration=30']


def test_the_lawn_through_the_graph_equals_offline_and_its_bag_reports_its_coverage(tmp_path):
    bag = tmp_path / 'bag'
    summary, traces, _ = launch(tmp_path, '--scenario', 'lawn', *DURATION, '--record', str(bag),
                                )
    config = load_config('lawn', 'realizable', sets=['mower_sim.duration=30'])
    ref = run_scenario('lawn', 'realizable', config)
    run = ref.tracking
    for wheel in ('left', 'right'):
        np.testing.assert_array_equal(traces[f'voltage_{wheel}'],
                                      run.motor_col(f'voltage_{wheel}'))
    for name in ('x_error', 'y_error', 'heading_error', 'x', 'y'):
        np.testing.assert_array_equal(traces[name], run.kin_col(name))
    graph = summary.pop('graph')
    assert graph['complete'] and graph['missing_motor_samples'] == 0
    assert summary == to_jsonable(ref.summary)
    cov = summary['coverage']
    assert cov['centre_in_free_space_fraction'] == 1.0 and cov['body_clearance_min_m'] > 0.04
    assert cov['mowed_area_m2'] > 0.5 and cov['mission_complete'] is False
    # The tracked path of the graph, checked against the polygons themselves.
    trajectory = config.build('trajectory_publisher')
    _, plan, _, _ = lawn_coverage(trajectory, np.zeros(1), np.zeros(1), np.zeros(1))
    assert shapely.contains_xy(plan.free.buffer(1e-9), traces['x'], traces['y']).all()

    out = tmp_path / 'report.json'
    rep = subprocess.run([sys.executable, '-m', 'mower_sim.reports.report_bag', str(bag), '--json',
                          str(out)], capture_output=True, text=True, timeout=300)
    assert rep.returncode == 0, rep.stderr
    reported = json.loads(out.read_text())
    assert reported['coverage'] == summary['coverage']
    assert 'coverage.covered_fraction' in rep.stdout
