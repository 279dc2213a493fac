"""The simulated robot: the two DC motors and the body, their disturbances and faults, the
robot's sensing, and the plant's lockstep and realtime pacing (no rclpy).
"""
