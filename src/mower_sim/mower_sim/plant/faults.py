"""Fault injection of the simulated plant (no rclpy): lost, late, corrupt and coarse samples.

``FaultInjector`` decides, sample by sample and from its own seed, what happens to what the
plant publishes. It is how the tests show that bad input never reaches a motor.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from mower_control.parameters import check_fields, spec


@dataclass(frozen=True)
class FaultParams:
    """What the plant does wrong on purpose (all off by default)."""

    drop_fraction: float = spec(0.0, unit='-', low=0.0, high=1.0,
                                description='Fraction of encoder samples (and, in realtime, '
                                            'poses) not published.')
    delay: float = spec(0.0, unit='s', low=0.0, high=10.0,
                        description='Realtime: every sample is published this late.')
    nan_burst_period: float = spec(0.0, unit='s', low=0.0, high=1e6,
                                   description='Every this often the encoder speeds are NaN '
                                               'for nan_burst_length; 0 = never.')
    nan_burst_length: float = spec(0.005, unit='s', low=0.0, high=1e3,
                                   description='Length of each NaN burst.')
    encoder_counts: int = spec(0, unit='1/rev', low=0, high=10 ** 9,
                               description='Encoder resolution: wheel angles are rounded to '
                                           '2 pi / counts; 0 = exact.')
    speed_resolution: float = spec(0.0, unit='rad/s', low=0.0, high=100.0,
                                   description='Wheel speeds are rounded to this; 0 = exact.')
    seed: int = spec(7, unit='-', low=0, high=2 ** 31 - 1, description='Seed of the drops.')

    def __post_init__(self) -> None:
        check_fields(self)

    @property
    def active(self) -> bool:
        return (self.drop_fraction > 0 or self.delay > 0 or self.nan_burst_period > 0
                or self.encoder_counts > 0 or self.speed_resolution > 0)


class FaultInjector:
    """Applies ``FaultParams`` to the plant's samples."""

    def __init__(self, params: FaultParams) -> None:
        self.p = params
        self._rng = np.random.default_rng(params.seed)
        self.dropped = 0
        self.corrupted = 0

    def drop(self) -> bool:
        """True if this sample is lost."""
        if self.p.drop_fraction > 0.0 and self._rng.random() < self.p.drop_fraction:
            self.dropped += 1
            return True
        return False

    def encoder(self, t: float, angles: Sequence[float],
                speeds: Sequence[float]) -> tuple[list[float], list[float]]:
        """The angles [rad] and speeds [rad/s] an encoder of this quality reports at ``t``."""
        angles, speeds = list(angles), list(speeds)
        if self.p.encoder_counts > 0:
            step = 2.0 * math.pi / self.p.encoder_counts
            angles = [round(a / step) * step for a in angles]
        if self.p.speed_resolution > 0.0:
            r = self.p.speed_resolution
            speeds = [round(w / r) * r for w in speeds]
        period = self.p.nan_burst_period
        if period > 0.0 and t > 0.0 and math.fmod(t, period) < self.p.nan_burst_length:
            speeds = [math.nan for _ in speeds]
            self.corrupted += 1
        return angles, speeds
