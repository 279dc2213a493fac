"""The tracking bands of the realizable profile, in one place (docs/bands.md says where each
comes from). ``mower-sim sweep`` and ``montecarlo`` score runs with them; the tracking tests
assert them."""

from __future__ import annotations

from typing import NamedTuple

from mower_control.laws.speed_controller import SpeedControllerParams


class Bands(NamedTuple):
    """What a tracking run of one scenario must meet."""

    settle_x: float        # x settles in its 0.01 m band by [s]
    settle_y: float        # y settles in its 0.01 m band by [s]
    settle_theta: float    # theta settles in its 0.01 rad band by [s]
    jitter: float          # steady-state voltage jitter at most [V]
    transient_ripple: float  # the same residual over the whole run from 0.2 s, at most [V]


BANDS = {'circle': Bands(3.5, 5.34, 1.3, 0.02, 0.5), 'detour': Bands(4.0, 5.36, 2.0, 0.05, 0.5)}
# With a robot's own sensing (config/sensing/rtk.yaml: the pose estimator in the loop), the
# settle times are the same, the voltages are held to what real positioning allows (the
# estimate moves by millimetres at each fix), and the true pose is held to the estimate's
# bands: TRUE_POSITION_M of the reference and TRUE_HEADING_RAD of the desired heading.
SENSING_BANDS = {name: b._replace(jitter=0.5, transient_ripple=1.0)
                 for name, b in BANDS.items()}
TRUE_POSITION_M = 0.02
TRUE_HEADING_RAD = 0.03
# A lawn mission is held to the detour's bands (it starts on its path, at rest).
BANDS['lawn'] = BANDS['detour']
SENSING_BANDS['lawn'] = SENSING_BANDS['detour']
# Coverage of the mowable area (what the blade can reach) that a lawn run must reach, at any
# stripe angle (docs/lawns.md).
MIN_COVERED_FRACTION = 0.99
# After settling, every error stays in its band: 0.01 m (x, y) and 0.01 rad (theta).
SETTLED_BAND = 0.01
# The battery: no applied voltage above it [V] (the motor controllers' default clamp).
BATTERY_V = SpeedControllerParams().voltage_limit
