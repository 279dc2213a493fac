"""Fitting what the paper leaves out: the damping B from the PI overshoot of Fig. 9.

The paper prints R_a, L_a, J, k_v, k_t but not B. Its PI loop (K_p = 8, K_i = 30) overshoots
the 0 -> 2 rad/s step by 9.45 %; the overshoot falls monotonically with B, so bisection on B
over the very simulation ``mower-sim`` runs finds the one value that reproduces it.
"""

from __future__ import annotations

import dataclasses

from mower_control.errors import ParameterError
from mower_sim.offline.metrics import overshoot_pct
from mower_control.laws.motor_model import MotorParams
from mower_control.laws.speed_controller import PidParams, SpeedControllerParams
from mower_sim.plant.plant import PlantParams
from mower_sim.offline.columns import SINGLE_COLUMNS
from mower_sim.offline.simulator import simulate_speed_loop

PAPER_PI_OVERSHOOT_PCT = 9.45   # Section IV-A, Fig. 9
STEP_TARGET = 2.0               # rad/s
# The paper's speed-loop figures come from a fine (continuous-time) simulation: their FPRRL
# chatter of +-0.003 V is what a 0.1 ms step gives (1 ms gives +-0.011 V). B is a property of
# the motor, so it is fitted at that step, where the PI's discretisation no longer matters
# (1 kHz would give 1.05 instead of 1.19: the first-sample integral, not the motor).
PAPER_SIMULATION_RATE = 10000.0  # Hz


def pi_overshoot(damping: float, pid: PidParams = PidParams(), duration: float = 3.0,
                 rate: float = PAPER_SIMULATION_RATE) -> float:
    """Overshoot [%] of the PI speed loop on the 0 -> 2 rad/s step for a given B.

    ``rate`` [Hz] is the step rate of the controller and plant.
    """
    motor = dataclasses.replace(MotorParams(), damping=damping)
    controller = SpeedControllerParams(control_law='PID', voltage_limit=0.0, pid=pid, model=motor)
    plant = PlantParams(left_motor=motor, right_motor=motor, motor_rate=rate,
                        kinematic_rate=rate)
    rec = simulate_speed_loop(controller, plant, STEP_TARGET, duration)
    return overshoot_pct(rec[:, SINGLE_COLUMNS.index('speed')], STEP_TARGET)


def fit_damping(target_pct: float = PAPER_PI_OVERSHOOT_PCT, low: float = 0.0,
                high: float = 10.0, tolerance: float = 1e-4,
                rate: float = PAPER_SIMULATION_RATE) -> float:
    """The damping B [N m s/rad] at which the PI overshoot equals ``target_pct``.

    Raises
    ------
    ParameterError
        If the target lies outside the overshoots of ``low`` and ``high``.
    """
    o_low, o_high = pi_overshoot(low, rate=rate), pi_overshoot(high, rate=rate)
    if not o_high <= target_pct <= o_low:
        raise ParameterError(f'overshoot: {target_pct} % is outside the [{o_high:.3f}, '
                             f'{o_low:.3f}] % reached for B in [{low}, {high}] N m s/rad')
    while high - low > tolerance:
        mid = 0.5 * (low + high)
        if pi_overshoot(mid, rate=rate) > target_pct:
            low = mid
        else:
            high = mid
    return 0.5 * (low + high)
