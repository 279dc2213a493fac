"""Two mowers in one ROS domain under /mower1 and /mower2: no crosstalk, each on its own."""


import numpy as np

from mower_sim.config.files import load_config
from mower_sim.offline.scenarios import run_scenario

from helpers import start_launch, stop


def test_two_namespaced_mowers_run_at_once_without_crosstalk(tmp_path):
    runs = []
    # The second mower has a different circle, so crosstalk would show in its traces.
    for ns, sets in (('mower1', []), ('mower2', ['trajectory_publisher.circle.radius=1.5'])):
        folder = tmp_path / ns
        folder.mkdir()
        args = ['--scenario', 'circle', '--duration', '10', '--namespace', ns, '--log-dir',
                str(folder / 'logs')]
        for s in sets:
            args += ['--set', s]
        runs.append((start_launch(folder, *args), sets))
    for (proc, _, npz), sets in runs:
        try:
            assert proc.wait(300) == 0, proc.stderr.read()
        finally:
            stop(proc)
        traces = dict(np.load(npz))
        cfg = load_config('circle', 'realizable', sets=sets + ['mower_sim.duration=10'])
        ref = run_scenario('circle', 'realizable', cfg).tracking
        # Each equals its own offline run bit for bit: nothing of the other mower got in.
        np.testing.assert_array_equal(traces['voltage_left'], ref.motor_col('voltage_left'))
        np.testing.assert_array_equal(traces['y_error'], ref.kin_col('y_error'))
