"""Test-wide settings: DDS isolated per run (own domain id, localhost discovery), and the
launcher's node logs in a folder of the run's own, not the user's ~/.ros/log."""

import os
import tempfile

# One ROS domain per test run, so parallel runs on one machine do not see each other; set
# before any rclpy import so nodes started by the tests inherit it. Under pytest-xdist each
# worker (gw0, gw1, ...) takes the next domain after the run's: the run's is chosen once, by the
# controller, whose environment the workers inherit (a ROS_DOMAIN_ID set by the user is it).
if 'MOWER_TEST_DOMAIN' not in os.environ:
    os.environ['MOWER_TEST_DOMAIN'] = os.environ.get('ROS_DOMAIN_ID',
                                                     str(1 + os.getpid() % 50 * 4))
_worker = os.environ.get('PYTEST_XDIST_WORKER', 'gw0')
_index = int(_worker[2:]) % 4 if _worker[2:].isdigit() else 0
os.environ['ROS_DOMAIN_ID'] = str(int(os.environ['MOWER_TEST_DOMAIN']) + _index)
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ['ROS_LOG_DIR'] = tempfile.mkdtemp(prefix='mower-tests-logs-')
# Every process this test run starts inherits this mark: the leak checks count those only, not
# another checkout's run or a benchmark beside this one (tests/ros/conftest.py).
os.environ['MOWER_TEST_RUN'] = f'{os.getpid()}-{os.urandom(4).hex()}'
