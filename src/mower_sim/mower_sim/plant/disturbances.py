"""Disturbances of the motor model: d(t) of (18) per wheel, and constant load torques.

``d(t)`` enters (18) as ``x2' = a x2 + b x1 + c u + d`` [rad/s^3]; physically it is an
armature-voltage disturbance of ``d / c`` volts (30 rad/s^3 is about 0.35 V for the paper's
motor). The plant injects it so, which makes it exactly the ``d`` of (18) when the plant equals
the nominal model. Per wheel:

    d(t) = step_amplitude * [t >= step_time]                       (42)
         + sine_amplitude * sin(sine_frequency * t + phase)        (44), right phase pi/2 = cos
         + n(t)                                                    bounded seeded noise

``n(t)`` is Gaussian with ``noise_std``, clipped to ``[-noise_bound, noise_bound]``, held for
``noise_period``; each wheel has its own stream, a pure function of (seed, wheel, sample), so
every process that needs it (offline simulator, plant node) draws the same numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mower_control._jit import kernel
from mower_control.parameters import check_fields, spec

NOISE_BLOCK = 4096


@dataclass(frozen=True)
class DisturbanceParams:
    """Disturbance settings of both wheels."""

    step_time: float = spec(2.5, unit='s', low=0.0, high=1e6,
                            description='Time of the step (42).')
    step_amplitude: float = spec(0.0, unit='rad/s^3', low=-1e6, high=1e6,
                                 description='Height of the step (42) (the paper: 100).')
    sine_amplitude: float = spec(0.0, unit='rad/s^3', low=0.0, high=1e6,
                                 description='Amplitude of the sine of (44) (the paper: 30).')
    sine_frequency: float = spec(0.05, unit='rad/s', low=0.0, high=1e4,
                                 description='Angular frequency of the sine of (44).')
    left_phase: float = spec(0.0, unit='rad', low=-2 * math.pi, high=2 * math.pi,
                             description='Phase of the left sine (44: sin).')
    right_phase: float = spec(0.5 * math.pi, unit='rad', low=-2 * math.pi, high=2 * math.pi,
                              description='Phase of the right sine (44: cos = sin + pi/2).')
    noise_std: float = spec(0.0, unit='rad/s^3', low=0.0, high=1e6,
                            description='Standard deviation of n(t) before clipping.')
    noise_bound: float = spec(1.0, unit='rad/s^3', low=0.0, high=1e6,
                              description='n(t) is clipped to [-bound, bound] (the paper: 1).')
    noise_period: float = spec(0.001, unit='s', low=1e-6, high=10.0,
                               description='Hold time of each noise sample.')
    seed: int = spec(1, unit='-', low=0, high=2 ** 31 - 1, description='Noise seed.')
    left_load_torque: float = spec(0.0, unit='N m', low=-1e4, high=1e4,
                                   description='Constant load torque on the left wheel.')
    right_load_torque: float = spec(0.0, unit='N m', low=-1e4, high=1e4,
                                    description='Constant load torque on the right wheel.')

    def __post_init__(self) -> None:
        check_fields(self)


class NoiseSource:
    """Random access to the noise samples n_k of one wheel: ``sample(k)`` or ``block(k0, n)``."""

    def __init__(self, params: DisturbanceParams, wheel: int) -> None:
        self._p = params
        self._wheel = wheel
        self._cache: dict[int, np.ndarray] = {}

    def _block(self, index: int) -> np.ndarray:
        block = self._cache.get(index)
        if block is None:
            seq = np.random.SeedSequence([self._p.seed, self._wheel, index])
            raw = np.random.Generator(np.random.PCG64(seq)).standard_normal(NOISE_BLOCK)
            bound = self._p.noise_bound
            block = np.clip(raw * self._p.noise_std, -bound, bound)
            if len(self._cache) > 4:
                self._cache.clear()
            self._cache[index] = block
        return block

    def sample(self, k: int) -> float:
        """Noise sample number ``k`` (held over ``[k, k + 1) * noise_period``)."""
        if self._p.noise_std == 0.0:
            return 0.0
        return float(self._block(k // NOISE_BLOCK)[k % NOISE_BLOCK])

    def range(self, start: int, count: int) -> np.ndarray:
        """Samples ``start .. start + count - 1`` as an array."""
        if self._p.noise_std == 0.0:
            return np.zeros(count)
        first, last = start // NOISE_BLOCK, (start + count - 1) // NOISE_BLOCK
        blocks = np.concatenate([self._block(b) for b in range(first, last + 1)])
        offset = start - first * NOISE_BLOCK
        return blocks[offset:offset + count]

    def samples(self, count: int) -> np.ndarray:
        """The first ``count`` samples as an array."""
        if self._p.noise_std == 0.0:
            return np.zeros(count)
        blocks = [self._block(b) for b in range((count + NOISE_BLOCK - 1) // NOISE_BLOCK)]
        return np.concatenate(blocks)[:count] if blocks else np.zeros(0)


@kernel
def disturbance_value(t: float, step_time: float, step_amplitude: float, sine_amplitude: float,
                      sine_frequency: float, phase: float, noise: float) -> float:
    """``d(t)`` of one wheel [rad/s^3] given its current noise sample."""
    d = noise
    if t >= step_time:
        d += step_amplitude
    if sine_amplitude != 0.0:
        d += sine_amplitude * math.sin(sine_frequency * t + phase)
    return d
