"""Simulated plant and offline closed-loop simulator of the mowing robot (no ROS imports)."""
