"""External plans: a nav_msgs/Path published once by another process before the trajectory
publisher starts is followed; a second one replaces it from where the robot is; an invalid
one is refused with the reason on /diagnostics and the robot does not move."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from rosbags.rosbag2 import Reader

from mower_sim.records.bag import TYPESTORE

from helpers import OutputWatcher, launch, stop

PLANNER = Path(__file__).with_name('plan_publisher.py')


def line(tmp_path, name, y, x0=0.0, x1=6.0, step=0.1, jump_at=None):
    xs = list(np.arange(x0, x1 + 1e-9, step))
    if jump_at is not None:
        xs = [x for x in xs if x < jump_at] + [x + 2.0 for x in xs if x >= jump_at]
    path = tmp_path / f'{name}.yaml'
    path.write_text(yaml.safe_dump({'frame_id': 'odom',
                                    'poses': [[float(x), float(y)] for x in xs]}))
    return str(path)


def start_planner(*args):
    proc = subprocess.Popen([sys.executable, str(PLANNER), *args], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    watcher = OutputWatcher(proc)
    watcher.wait_for('published 1', timeout=60)
    return proc, watcher


def planner_statuses(bag):
    """The trajectory publisher's /diagnostics: (level, message, values) in order."""
    out = []
    with Reader(bag) as reader:
        for conn, _, raw in reader.messages():
            if conn.topic != '/diagnostics':
                continue
            for s in TYPESTORE.deserialize_cdr(raw, conn.msgtype).status:
                if s.name.endswith('trajectory_publisher'):
                    out.append((s.level, s.message, {kv.key: kv.value for kv in s.values}))
    return out


def test_a_plan_published_before_start_is_followed_and_a_second_replaces_it(tmp_path):
    first = line(tmp_path, 'first', 0.5, x0=0.5)
    second = line(tmp_path, 'second', 0.8, x1=6.5)
    planner, watcher = start_planner(first, '10.0', second)
    try:
        summary, traces, _ = launch(tmp_path, '--scenario', 'plan', '--set',
                                    'mower_sim.duration=30', '--record', str(tmp_path / 'bag'))
    finally:
        assert stop(planner) == 0, watcher.text
    t, x, y = traces['t_kin'], traces['x'], traces['y']
    assert 'published 2' in watcher.text
    # Along the first plan (y = 0.5) until the second arrives at 10 s ...
    before = t < 10.0
    assert np.abs(y[before] - 0.5).max() < 0.01
    assert x[before][-1] > 1.0                          # it drove: ~0.9 m in 10 s
    # ... then on the second (y = 0.8) from where the robot was, still heading along x.
    after = t > 20.0
    assert np.abs(y[after] - 0.8).max() < 0.01
    assert np.all(np.diff(x[t > 10.0]) > -1e-4)
    assert x[-1] > x[before][-1] + 0.8
    statuses = planner_statuses(tmp_path / 'bag')
    level, message, values = statuses[-1]
    assert values['plans_accepted'] == '2' and values['plans_refused'] == '0', statuses[-1]
    assert level == 0

    # mower-sim follows the same plans from files: the YAML of the first, and the bag (its
    # last plan, the second) from the robot's start.
    for source, length in ((first, 5.5), (str(tmp_path / 'bag'), 6.0)):
        out = tmp_path / 'offline.json'
        proc = subprocess.run([sys.executable, '-m', 'mower_sim.cli', 'run', 'plan', '--set',
                               f'trajectory_publisher.plan.file={source}', '--json', str(out)],
                              capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stderr
        offline = json.loads(out.read_text())
        assert offline['planned_path_length_m'] == pytest.approx(length, abs=0.02)
        assert offline['in_band_until_end'] is True


def test_an_invalid_plan_is_refused_with_the_reason_and_nothing_moves(tmp_path):
    jumpy = line(tmp_path, 'jumpy', 0.5, x0=0.5, jump_at=2.0)
    planner, watcher = start_planner(jumpy)
    try:
        summary, traces, _ = launch(tmp_path, '--scenario', 'plan', '--set',
                                    'mower_sim.duration=8', '--record', str(tmp_path / 'bag'))
    finally:
        assert stop(planner) == 0, watcher.text
    assert np.abs(traces['x'] - 0.5).max() < 1e-3 and np.abs(traces['y'] - 0.5).max() < 1e-3
    assert np.abs(traces['speed_left']).max() < 0.01
    statuses = planner_statuses(tmp_path / 'bag')
    refused = [s for s in statuses if s[1].startswith('plan refused')]
    assert refused, statuses
    level, message, values = refused[-1]
    assert level == 1                                   # WARN
    assert 'more than plan.max_pose_spacing = 1.0 m (a jump)' in message
    assert values['plans_accepted'] == '0' and values['plans_refused'] == '1'
