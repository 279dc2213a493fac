"""References in time: path primitives and the paper's circle and detour (``references``), the
builder of corners and turns (``path_builder``), lawns with keep-out zones (``lawn``), external
plans (``plans``), which reference a run follows (``trajectory``) and the mission's clock.

In layers (docs/architecture.md): ``references`` imports no other path module, ``trajectory``
sits above them all. Imports the base modules only; no rclpy, no messages.
"""
