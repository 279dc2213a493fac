"""Permanent-magnet DC drive motor: parameters and the state-space coefficients of (18)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

from mower_control._jit import kernel
from mower_control.parameters import check_fields, spec


class MotorConstants(NamedTuple):
    """Motor parameters in the flat form the step kernels take (SI units)."""

    resistance: float    # R_a [ohm]
    inductance: float    # L_a [H]
    inertia: float       # J [kg m^2]
    emf_constant: float  # k_v [V s/rad]
    torque_constant: float  # k_t [N m/A]
    damping: float       # B [N m s/rad]


@kernel
def input_gain(m: 'MotorConstants | MotorParams') -> float:
    """``c = k_t / (L_a J)`` of (18) [rad/(V s^3)], the input gain of the acceleration, of a
    ``MotorConstants`` or ``MotorParams``. The law, the observer and the plant's disturbance
    input (a ``d`` of (18) applied as the voltage ``d / c``) all use this one."""
    return m.torque_constant / (m.inductance * m.inertia)


@dataclass(frozen=True)
class MotorParams:
    """Electrical and mechanical constants of one drive motor, eqs. (8)-(14).

    The defaults are the paper's (Section IV-A); the damping ``B`` is not printed and is fitted
    to the PI overshoot of Fig. 9 (``mower-sim fit-damping``; docs/paper_notes.md V1).
    """

    resistance: float = spec(2.0, unit='ohm', low=1e-6, high=1e3,
                             description='Armature resistance R_a, eq. (9).')
    inductance: float = spec(0.02, unit='H', low=1e-6, high=10.0,
                             description='Armature inductance L_a, eq. (9).')
    inertia: float = spec(10.1, unit='kg m^2', low=1e-9, high=1e4,
                          description='Rotor plus load inertia J about the wheel axis, eq. (12).')
    emf_constant: float = spec(1.8, unit='V s/rad', low=0.0, high=1e3,
                               description='Back-EMF constant k_v, eq. (9).')
    torque_constant: float = spec(17.2, unit='N m/A', low=1e-9, high=1e3,
                                  description='Torque constant k_t, eq. (12).')
    damping: float = spec(1.19, unit='N m s/rad', low=0.0, high=1e3,
                          description='Viscous damping B, eq. (12); fitted to the 9.45 % PI '
                                      'overshoot (not printed in the paper).')

    def __post_init__(self) -> None:
        check_fields(self)

    @property
    def a(self) -> float:
        """``a = -(R_a J + L_a B) / (L_a J)`` of (18) [1/s], derived from (17)."""
        return -(self.resistance * self.inertia + self.inductance * self.damping) / (
            self.inductance * self.inertia)

    @property
    def b(self) -> float:
        """``b = -(R_a B + k_v k_t) / (L_a J)`` of (18) [1/s^2].

        The printed ``b`` is garbled (docs/paper_notes.md M2); this is the coefficient of the
        denominator of (17).
        """
        return -(self.resistance * self.damping + self.emf_constant * self.torque_constant) / (
            self.inductance * self.inertia)

    @property
    def c(self) -> float:
        """``c`` of (18) [rad/(V s^3)] (``input_gain``)."""
        return input_gain(self)

    def steady_speed(self, voltage: float) -> float:
        """Speed [rad/s] the unloaded motor settles at under ``voltage`` [V]: ``-c U / b``."""
        return -self.c * voltage / self.b

    def constants(self) -> MotorConstants:
        """Return the flat tuple the step kernels take."""
        return MotorConstants(resistance=self.resistance, inductance=self.inductance,
                              inertia=self.inertia, emf_constant=self.emf_constant,
                              torque_constant=self.torque_constant, damping=self.damping)
