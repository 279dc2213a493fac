"""The paper's laws as kernels that take ``dt``: motor model, ESO, reaching laws, setpoint
filter, speed controller, heading, differentiator, kinematic controller, wheel mapping.

Imports only the base modules of ``mower_control`` (``robot``, ``parameters``, ``geometry``,
``errors``, ``_jit``). No rclpy, no messages.
"""
