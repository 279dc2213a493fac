"""mower-launch --live: a lockstep circle served to Foxglove clients (tests/ros/foxglove_client.py,
written from the protocol). A client that reads receives the pose on /tf, the reference, the
errors and both wheels' states and voltages, each equal to what the monitor recorded at that
stamp, and the scene with the plan; a client that subscribes and never reads changes nothing;
the run's metrics equal a run without --live."""

import math
import re
import subprocess
import sys

import numpy as np

from foxglove_client import FoxgloveClient
from helpers import OutputWatcher, launch

ARGS = ('--scenario', 'circle', '--duration', '20')


def run_live(tmp_path):
    """The circle with --live 0, a reading and a stalled client; (summary, traces, client)."""
    import json
    cmd = [sys.executable, '-m', 'mower_sim.graph.launcher', '--no-progress', '--json',
           str(tmp_path / 'run.json'), '--traces', str(tmp_path / 'run.npz'), *ARGS,
           '--live', '0']
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    out = OutputWatcher(proc)
    reader = stalled = None
    try:
        out.wait_for('live view on ws://', 60)
        port = int(re.search(r'live view on ws://[\d.]+:(\d+)', out.text).group(1))
        reader = FoxgloveClient(port)
        stalled = FoxgloveClient(port, read=False)
        assert proc.wait(300) == 0, out.text
    finally:
        if proc.poll() is None:
            proc.terminate()
            proc.wait(30)
        for client in (reader, stalled):
            if client is not None:
                client.close()
    return json.loads((tmp_path / 'run.json').read_text()), \
        dict(np.load(tmp_path / 'run.npz')), reader, out.text


def at(t_ns, stamps_s, values):
    """The recorded value at the stamp of a live message (stamps equal to the ns)."""
    k = int(np.argmin(np.abs(stamps_s - t_ns * 1e-9)))
    assert abs(stamps_s[k] - t_ns * 1e-9) < 1e-7, (t_ns, stamps_s[k])
    return values[k]


def test_the_live_view_serves_the_run_and_changes_no_metric(tmp_path):
    (tmp_path / 'live').mkdir()
    (tmp_path / 'plain').mkdir()
    summary, traces, client, text = run_live(tmp_path / 'live')
    plain, _, _ = launch(tmp_path / 'plain', *ARGS)
    assert 'Foxglove' in text and 'config/foxglove/mower_live.json' in text
    # The metrics of the run do not depend on the view.
    assert {k: v for k, v in summary.items() if k != 'graph'} == \
        {k: v for k, v in plain.items() if k != 'graph'}
    live = summary['graph']['live']
    assert live['clients'] == 2 and live['messages_sent'] > 0, live
    m = client.messages
    for topic in ('/tf', '/reference', '/tracking', '/wheels/left', '/wheels/right', '/scene',
                  '/live_view'):
        assert m[topic], (topic, {k: len(v) for k, v in m.items()})
    # The pose: odom -> base_link at the tracked pose of that stamp.
    t_kin = traces['t_kin']
    for log_time, tf in m['/tf']:
        assert (tf.parent_frame_id, tf.child_frame_id) == ('odom', 'base_link')
        assert tf.timestamp.seconds * 10**9 + tf.timestamp.nanos == log_time
        assert tf.translation.x == at(log_time, t_kin, traces['x'])
        assert tf.translation.y == at(log_time, t_kin, traces['y'])
        yaw = 2.0 * np.arctan2(tf.rotation.z, tf.rotation.w)
        theta = at(log_time, t_kin, traces['desired_heading'] + traces['heading_error'])
        assert abs(np.angle(np.exp(1j * (yaw - theta)))) < 1e-9
    for log_time, rec in m['/tracking']:
        assert rec['x_error'] == at(log_time, t_kin, traces['x_error'])
        assert rec['heading_error'] == at(log_time, t_kin, traces['heading_error'])
        assert rec['position_error'] == math.hypot(rec['x_error'], rec['y_error'])
    for wheel in ('left', 'right'):
        for log_time, rec in m[f'/wheels/{wheel}']:
            assert rec['voltage'] == at(log_time, traces['t'], traces[f'voltage_{wheel}'])
            assert rec['speed'] == at(log_time, traces['t'], traces[f'speed_{wheel}'])
    # The messages span the run (the view sends while it goes, not at its end).
    stamps = [t for t, _ in m['/tracking']]
    assert min(stamps) < 10e9 and max(stamps) > 15e9, (min(stamps), max(stamps))
    # The scene: the plan (the circle's mow_path) and the robot's body on base_link.
    ids = {e.id for _, update in m['/scene'] for e in update.entities}
    assert 'robot' in ids and any(i.startswith('plan') for i in ids), ids
    plan = next(e for _, u in m['/scene'] for e in u.entities if e.id.startswith('plan'))
    line = np.array([(p.x, p.y) for p in plan.lines[0].points])
    assert len(line) > 50, len(line)
    # ... it is the path the reference runs along: each reference point lies on it.
    for _, ref in m['/reference']:
        p = np.array([ref.pose.position.x, ref.pose.position.y])
        assert distance_to_polyline(p, line) < 0.01, p


def distance_to_polyline(p, line):
    a, b = line[:-1], line[1:]
    ab = b - a
    u = np.clip(np.einsum('ij,ij->i', p - a, ab) / np.maximum(
        np.einsum('ij,ij->i', ab, ab), 1e-18), 0.0, 1.0)
    return float(np.min(np.hypot(*(a + u[:, None] * ab - p).T)))


def test_the_layout_file_is_the_views_layout_and_names_its_channels():
    import json
    from pathlib import Path
    from mower_sim.graph.live_view import CHANNELS, LAYOUT_FILE, layout
    shipped = Path(__file__).resolve().parents[2] / LAYOUT_FILE
    assert json.loads(shipped.read_text()) == json.loads(layout().to_json())
    named = set(re.findall(r'"(/[a-z_/]+)[".]', shipped.read_text()))
    assert named and named <= set(CHANNELS), named - set(CHANNELS)


def test_a_port_that_is_taken_is_refused_naming_it(tmp_path):
    import socket
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        s.listen()
        port = s.getsockname()[1]
        _, _, proc = launch(tmp_path, *ARGS, '--live', str(port), check=False, timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert f'--live {port}' in proc.stderr, proc.stderr
