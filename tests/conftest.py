"""Test-wide settings: DDS isolated per run (own domain id, localhost discovery)."""

import os

# One ROS domain per test run, so parallel runs on one machine do not see each other; set
# before any rclpy import so nodes started by the tests inherit it.
os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 200))
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
