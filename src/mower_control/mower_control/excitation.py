"""The calibration run's voltage sequence: what excites a wheel's motor enough to identify
its model (18) from voltage and speed (``mower_sim.calibration.identification``).

Per wheel, from the first encoder sample (t = 0): ``rest`` seconds at 0 V (the fit starts
the model at rest), a step to ``+step_voltage`` and one to ``-step_voltage`` (each
``step_time``: the slow mechanical pole and the gain), ``rest`` at 0 V, then a pseudo-random
binary sequence of ``+-prbs_voltage`` with bits of ``prbs_bit_time`` for ``prbs_time`` (the fast
electrical pole, about 100 rad/s for the paper's motor), then 0 V. The right wheel runs the
same sequence with the opposite sign, so a robot that is not lifted after all turns on the
spot instead of driving off; docs/calibration.md asks for the robot to be lifted (wheels free).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mower_control.parameters import check_fields, spec


@dataclass(frozen=True)
class ExcitationParams:
    """The voltage sequence of the calibration run (within the battery)."""

    step_voltage: float = spec(12.0, unit='V', low=0.0, high=48.0,
                               description='Height of the two voltage steps.')
    step_time: float = spec(2.5, unit='s', low=0.1, high=60.0,
                            description='Length of each step (several mechanical time '
                                        'constants).')
    rest: float = spec(0.5, unit='s', low=0.05, high=60.0,
                       description='0 V before, between and after the parts.')
    prbs_voltage: float = spec(8.0, unit='V', low=0.0, high=48.0,
                               description='Amplitude of the pseudo-random binary sequence.')
    prbs_bit_time: float = spec(0.02, unit='s', low=1e-3, high=10.0,
                                description='Length of one bit of the sequence.')
    prbs_time: float = spec(6.0, unit='s', low=0.0, high=600.0,
                            description='Length of the sequence.')
    seed: int = spec(7, unit='-', low=0, high=2 ** 31 - 1,
                     description='Seed of the sequence\'s bits.')
    voltage_limit: float = spec(24.0, unit='V', low=0.0, high=1e4,
                                description='The battery: no part may ask for more.')
    wait_for_subscribers: int = spec(1, unit='-', low=0, high=100,
                                     description='The sequence starts once each voltage topic '
                                                 'has this many subscribers (the driver; 2 '
                                                 'with a recorder); 0 V until then.')

    def __post_init__(self) -> None:
        check_fields(self)
        from mower_control.errors import ParameterError
        for name in ('step_voltage', 'prbs_voltage'):
            if getattr(self, name) > self.voltage_limit:
                raise ParameterError(f'{name} = {getattr(self, name)} V is above voltage_limit '
                                     f'= {self.voltage_limit} V')

    @property
    def duration(self) -> float:
        """Length of the whole sequence [s], the final rest included."""
        return 3.0 * self.rest + 2.0 * self.step_time + self.prbs_time + self.rest

    def bits(self) -> np.ndarray:
        """The sequence's bits (+1 / -1)."""
        count = int(math.ceil(self.prbs_time / self.prbs_bit_time)) + 1
        return np.where(np.random.default_rng(self.seed).random(count) < 0.5, -1.0, 1.0)


def excitation_voltage(p: ExcitationParams, bits: np.ndarray, t: float) -> float:
    """The voltage [V] at ``t`` [s] after the first sample (left wheel; the right is minus)."""
    edges = np.cumsum([p.rest, p.step_time, p.step_time, p.rest, p.prbs_time])
    if t < edges[0]:
        return 0.0
    if t < edges[1]:
        return p.step_voltage
    if t < edges[2]:
        return -p.step_voltage
    if t < edges[3]:
        return 0.0
    if t < edges[4]:
        return p.prbs_voltage * float(bits[int((t - edges[3]) / p.prbs_bit_time)])
    return 0.0
