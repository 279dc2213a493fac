"""Every decision around a law: input checks (``guards``), the building blocks (``blocks``: the
setpoint schedule, the e-stop latch, the reference buffer, ...), the motor and kinematic
supervisors, and the nodes' own settings.

Imports ``laws``, ``paths``, ``estimation`` and the base modules; no rclpy, no messages.
"""
