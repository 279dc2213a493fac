"""Test-wide settings: DDS isolated per run (own domain id, localhost discovery), and the
launcher's node logs in a folder of the run's own, not the user's ~/.ros/log."""

import os
import tempfile

# One ROS domain per test run, so parallel runs on one machine do not see each other; set
# before any rclpy import so nodes started by the tests inherit it.
os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 200))
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ['ROS_LOG_DIR'] = tempfile.mkdtemp(prefix='mower-tests-logs-')
# Every process this test run starts inherits this mark: the leak checks count those only, not
# another checkout's run or a benchmark beside this one (tests/ros/conftest.py).
os.environ['MOWER_TEST_RUN'] = f'{os.getpid()}-{os.urandom(4).hex()}'
