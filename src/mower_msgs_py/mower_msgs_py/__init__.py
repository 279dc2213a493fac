"""The mower's ROS interface: topics, QoS, frames, conversions, parameters from dataclasses."""
