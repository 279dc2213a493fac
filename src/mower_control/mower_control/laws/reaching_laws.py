"""Reaching laws of the speed sliding-mode controller (Table 1, eqs. (38), (39)).

Each function returns ``R(s)`` such that the law imposes ``ds/dt = -R(s)`` on the sliding
variable ``s`` (= s4 of eq. (36), unit rad/s^2). With the corrected control law (41) the
closed loop obeys ``ds/dt = -R(s) - (d - d_hat)``.
"""

import math

from mower_control._jit import kernel

# Law codes used by the step kernels (strings at the parameter level).
LAW_PID = 0
LAW_EERL = 1
LAW_FPRRL = 2
LAW_IFPRRL = 3
LAW_CODES = {'PID': LAW_PID, 'EERL': LAW_EERL, 'FPRRL': LAW_FPRRL, 'IFPRRL': LAW_IFPRRL}


@kernel
def sign(s: float) -> float:
    """Return sign(s) with sign(0) = 0."""
    if s > 0.0:
        return 1.0
    if s < 0.0:
        return -1.0
    return 0.0


@kernel
def eerl(s: float, k: float, delta: float, alpha: float, p: float, varpi: float,
         epsilon: float) -> float:
    """Enhanced exponential reaching law [38], Table 1 row EERL.

    ``R(s) = k / (delta + (1 - delta) exp(-alpha |s|^p)) |s|^varpi sgn(s) + epsilon s``.
    Table 1 prints the exponent inside ``exp`` as ``s4^p``; ``|s4|^p`` is meant
    (docs/paper_notes.md M8).
    """
    a = abs(s)
    return k / (delta + (1.0 - delta) * math.exp(-alpha * a ** p)) * a ** varpi * sign(s) \
        + epsilon * s


@kernel
def fprrl(s: float, k: float, rho: float, sigma: float, varpi: float) -> float:
    """Fractional power rate reaching law [40], eq. (38).

    ``R(s) = k / (rho + sigma^|s|) |s|^varpi sgn(s)``; Table 1's second "sigma = 0.3" is the
    exponent ``varpi`` (docs/paper_notes.md M8).
    """
    a = abs(s)
    return k / (rho + sigma ** a) * a ** varpi * sign(s)


@kernel
def ifprrl(s: float, k: float, rho: float, sigma: float, varpi: float,
           epsilon: float) -> float:
    """Improved FPRRL of the paper, eq. (39): FPRRL plus ``epsilon / (rho + sigma^|s|) s``."""
    scale = 1.0 / (rho + sigma ** abs(s))
    return k * scale * abs(s) ** varpi * sign(s) + epsilon * scale * s
