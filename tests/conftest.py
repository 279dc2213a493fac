"""Test-wide settings: DDS isolated per run (own domain id, localhost discovery), and the
launcher's node logs in a folder of the run's own, not the user's ~/.ros/log."""

import os
import tempfile

# One ROS domain per test run, so parallel runs on one machine do not see each other; set
# before any rclpy import so nodes started by the tests inherit it.
# Under pytest-xdist each worker has a domain of its own: the run's (from the controller's
# pid, the workers' parent) and the worker's number.
_worker = os.environ.get('PYTEST_XDIST_WORKER', '')
if _worker.startswith('gw') and _worker[2:].isdigit():
    os.environ.setdefault('ROS_DOMAIN_ID', str(1 + (os.getppid() % 50) * 4 + int(_worker[2:]) % 4))
else:
    os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 200))
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ['ROS_LOG_DIR'] = tempfile.mkdtemp(prefix='mower-tests-logs-')
# Every process this test run starts inherits this mark: the leak checks count those only, not
# another checkout's run or a benchmark beside this one (tests/ros/conftest.py).
os.environ['MOWER_TEST_RUN'] = f'{os.getpid()}-{os.urandom(4).hex()}'
