"""A node that must be killed at the end of a run leaves no Fast DDS files behind: the
launcher names it and removes what its clean exit would have removed."""

import argparse
import sys
import time

from mower_sim import launcher
from mower_sim.graph import NodeSpec
from mower_sim.shm import fastdds_files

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
                           [sys.executable, '-c', STUCK], dict(__import__('os').environ),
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
    assert not fastdds_files() - before
