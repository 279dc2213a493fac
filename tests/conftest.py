"""Test-wide settings: DDS isolated per run (own domain id, localhost discovery), and the
launcher's node logs in a folder of the run's own, not the user's ~/.ros/log."""

import os
import tempfile

import ros_domains

# One ROS domain per test run, so parallel runs on one machine do not see each other; set
# before any rclpy import so nodes started by the tests inherit it. The run takes a block of
# four domains that no process on the machine uses (tests/ros_domains.py; a ROS_DOMAIN_ID in
# the shell, a robot's, is not taken over). Under pytest-xdist each worker (gw0, gw1, ...)
# takes the next domain of the block: the block is chosen once, by the controller, which
# holds its lock for the run and whose environment the workers inherit. MOWER_TEST_DOMAIN set
# by the user is the block's first domain.
if 'MOWER_TEST_DOMAIN' not in os.environ:
    _base, _DOMAIN_LOCK = ros_domains.reserve(4, 1 + os.getpid() % 50 * 4)
    os.environ['MOWER_TEST_DOMAIN'] = str(_base)
    os.environ['MOWER_TEST_DOMAIN_LOCK'] = _DOMAIN_LOCK.name
_worker = os.environ.get('PYTEST_XDIST_WORKER', 'gw0')
_index = int(_worker[2:]) % 4 if _worker[2:].isdigit() else 0
os.environ['ROS_DOMAIN_ID'] = str(int(os.environ['MOWER_TEST_DOMAIN']) + _index)
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ['ROS_LOG_DIR'] = tempfile.mkdtemp(prefix='mower-tests-logs-')
# Every process this test run starts inherits this mark: the leak checks count those only, not
# another checkout's run or a benchmark beside this one (tests/ros/conftest.py).
os.environ['MOWER_TEST_RUN'] = f'{os.getpid()}-{os.urandom(4).hex()}'
