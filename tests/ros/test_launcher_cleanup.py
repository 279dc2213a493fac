"""A node that must be killed at the end of a run leaves no Fast DDS files behind: the
launcher names it and removes what its clean exit would have removed, and never a file a
live participant uses."""

import argparse
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from mower_sim.graph import launcher
from mower_sim.config.layouts import NodeSpec
from mower_sim.graph.shm import fastdds_files, remove_zombies, zombies

# A real rclpy participant that ignores SIGINT and SIGTERM, so only SIGKILL ends it.
STUCK = '''
import signal, time
import rclpy
from std_msgs.msg import Bool
rclpy.init()
node = rclpy.create_node('stuck_node')
node.create_publisher(Bool, 'stuck', 1)
signal.signal(signal.SIGINT, signal.SIG_IGN)
signal.signal(signal.SIGTERM, signal.SIG_IGN)
print('ready', flush=True)
while True:
    time.sleep(1.0)
'''


def test_a_node_killed_at_stop_is_named_and_its_dev_shm_files_removed(tmp_path, monkeypatch):
    monkeypatch.setattr(launcher, 'STOP_GRACE_S', 1.0)
    before = fastdds_files()
    run = launcher.Launch(argparse.Namespace())
    child = launcher.Child(NodeSpec('stuck_node', 'mower_sim', 'stuck'),
                           [sys.executable, '-c', STUCK], dict(os.environ),
                           tmp_path)
    run.children.append(child)
    deadline = time.monotonic() + 30.0
    while 'ready' not in child.log_path.read_text() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert fastdds_files() - before, 'the participant made no /dev/shm files'
    run.shutdown()                  # as mower-launch ends a run
    run.remove_stale_shm(before)
    assert run.unclean == ['stuck_node']
    assert child.proc.returncode == -9
    assert run.zombies_removed
    # None of its files is left (another checkout's live graph may have made its own meanwhile).
    assert not zombies(among=fastdds_files() - before)


# A live participant with a peer, so that it has ports it listens on and ports it sends to.
LIVE = '''
import time
import rclpy
from std_msgs.msg import Bool
from mower_msgs_py.nodes.node_main import init, spin, teardown
init()
node = rclpy.create_node('live_node')
pub = node.create_publisher(Bool, 'live', 1)
heard = []


def on_message(msg):
    # Matched with the peer both ways, then 50 messages on: data has flowed both ways.
    if pub.get_subscription_count() >= 2 and node.count_publishers('live') >= 2:
        heard.append(1)
        if len(heard) == 50:
            print('peer', flush=True)


node.create_subscription(Bool, 'live', on_message, 1)
node.create_timer(0.01, lambda: pub.publish(Bool(data=True)))
print('ready', flush=True)
spin(node)
teardown([node])
'''


def test_the_files_of_live_participants_are_never_removed(tmp_path):
    before = fastdds_files()
    from helpers import OutputWatcher
    procs = [subprocess.Popen([sys.executable, '-c', LIVE], stdout=subprocess.PIPE, text=True)
             for _ in range(2)]
    try:
        for proc in procs:              # discovered each other, ports opened both ways
            OutputWatcher(proc).wait_for('peer', 90)
        live = files_of([p.pid for p in procs])
        assert any(n.startswith('sem.') for n in live)     # semaphores are checked too
        # Port files other processes map too (another test run's, a graph beside this test).
        shared = live & files_of(other_pids([p.pid for p in procs]))
        assert not set(remove_zombies(among=fastdds_files() - before))
        assert live <= fastdds_files()
    finally:
        codes = []
        for proc in procs:              # one at a time, as mower-launch does (Launch.shutdown)
            proc.send_signal(signal.SIGINT)
            codes.append(proc.wait(30))
    assert codes == [0, 0]
    # Their own clean exit removed their segments, and left no port file unused (a port may be
    # shared with another live participant, which keeps it; when that one ends at the same
    # time, as another test run's may, Fast DDS leaves the port's file: only such a one may be
    # left unused). A file that was there before the test is not theirs to remove.
    left = (live - before) & fastdds_files()
    assert not {n for n in left if 'port' not in n}
    unused = set(zombies(among=left))
    assert not unused - shared - {f'sem.{n}_mutex' for n in shared}, (unused, shared)


def other_pids(ours) -> list[int]:
    """Every process but ``ours`` and this one."""
    skip = set(ours) | {os.getpid()}
    return [int(p.name) for p in Path('/proc').iterdir()
            if p.name.isdigit() and int(p.name) not in skip]


def files_of(pids) -> set[str]:
    """The Fast DDS files the processes ``pids`` map, with their ports' semaphores (opened
    only while locked)."""
    mapped = set()
    for pid in pids:
        try:
            maps = Path(f'/proc/{pid}/maps').read_text()
        except OSError:                  # gone meanwhile, or not ours to read
            continue
        for line in maps.splitlines():
            if '/dev/shm/' in line:
                mapped.add(line.split('/dev/shm/')[1].split(' (deleted)')[0])
    mapped &= fastdds_files()
    return mapped | {f'sem.{n}_mutex' for n in mapped} & fastdds_files()


def test_every_run_keeps_its_node_logs_under_ros_log_dir_and_names_the_folder(tmp_path):
    env = dict(os.environ, ROS_LOG_DIR=str(tmp_path))
    base = [sys.executable, '-m', 'mower_sim.graph.launcher', '--no-progress', '--scenario',
            'circle', '--duration', '0.5', '--layout', 'processes']
    ok = subprocess.run(base, capture_output=True, text=True, timeout=300, env=env)
    assert ok.returncode == 0, ok.stderr
    (first,) = list(tmp_path.glob('mower-launch-*'))
    assert f'the node logs are kept in {first}' in ok.stderr
    assert (first / 'kinematic_controller.log').read_text()
    # A node refusing its parameters: the run fails, and its logs are kept too, and named.
    bad = subprocess.run(base + ['--set', 'motors.acceleration_source=plant'],
                         capture_output=True, text=True, timeout=300, env=env)
    assert bad.returncode == 2
    kept = [p for p in tmp_path.glob('mower-launch-*') if p != first]
    assert len(kept) == 1 and f'the node logs are kept in {kept[0]}' in bad.stderr
    assert (kept[0] / 'left_motor_controller.log').exists()
