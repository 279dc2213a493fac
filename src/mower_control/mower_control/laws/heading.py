"""Desired heading theta_d from the position law, eqs. (27), (30)-(32).

(30) is the angle of ``(u1, u2)`` in [0, 2 pi) by quadrant, with the misprints corrected
(docs/paper_notes.md M5): quadrant II is ``arctan(|u1|/u2) + pi/2`` and quadrant IV
``arctan(u1/|u2|) + 3 pi/2``; the fifth case is ``u1 > 0, u2 = 0``. (31) adds ``2 n pi`` and
counts ``n`` up on a crossing from quadrant IV to I and down on I to IV, so theta_d is
continuous. The counter is kept here in its general form: a jump of the quadrant angle by
more than pi between two steps is a crossing of the positive u1 axis.
"""

import math

from mower_control._jit import kernel
from mower_control.geometry import TWO_PI

HALF_PI = 0.5 * math.pi


@kernel
def quadrant_angle(u1: float, u2: float) -> float:
    """Angle of the vector ``(u1, u2)`` in [0, 2 pi) by the case analysis of (30)."""
    if u1 > 0.0 and u2 > 0.0:
        return math.atan(u2 / u1)                      # quadrant I
    if u1 < 0.0 and u2 > 0.0:
        return math.atan(-u1 / u2) + HALF_PI           # quadrant II (corrected)
    if u1 < 0.0 and u2 < 0.0:
        return math.atan(u2 / u1) + math.pi            # quadrant III
    if u1 > 0.0 and u2 < 0.0:
        return math.atan(u1 / -u2) + 3.0 * HALF_PI     # quadrant IV (corrected)
    if u1 > 0.0:
        return 0.0                                      # u2 = 0 (corrected case 5)
    if u2 > 0.0:
        return HALF_PI                                  # u1 = 0
    if u1 < 0.0:
        return math.pi
    if u2 < 0.0:
        return 3.0 * HALF_PI
    return -1.0                                         # u1 = u2 = 0: undefined


@kernel
def continuous_heading(u1: float, u2: float, previous_angle: float,
                       turns: float) -> tuple[float, float, float]:
    """Apply (31): return ``(theta_d, quadrant_angle, turns)``.

    ``previous_angle`` is the quadrant angle of the last step and ``turns`` the counter n.
    When ``u1 = u2 = 0`` the direction is undefined and the previous one is kept.
    """
    phi = quadrant_angle(u1, u2)
    if phi < 0.0:
        phi = previous_angle
    elif phi - previous_angle < -math.pi:
        turns += 1.0                                    # quadrant IV -> I
    elif phi - previous_angle > math.pi:
        turns -= 1.0                                    # quadrant I -> IV
    return TWO_PI * turns + phi, phi, turns
