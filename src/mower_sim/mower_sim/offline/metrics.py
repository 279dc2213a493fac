"""Performance metrics of recorded runs (numpy only; definitions: docs/paper_notes.md V4).

Every function takes sample times ``t`` [s] and a trace; a quantity that is not reached
(never settles, never arrives) is ``None``, never a made-up number.
"""

from __future__ import annotations

from typing import Any, Iterable

import numpy as np

# A trace: a 1-D array of samples.
Trace = np.ndarray

JITTER_AVERAGE_S = 0.010   # width of the centred moving average the jitter is measured around
# Start of the window of ``transient_ripple_V`` [s]: the whole run but the very first steps.
TRANSIENT_FROM_S = 0.2


def settle_time(t: Trace, error: Trace, band: float,
                start: float | None = None) -> float | None:
    """Time after which ``|error| <= band`` until the end of the run [s].

    Measured from the run's start, ``t = 0`` (not from the first sample: a graph whose first
    pose came late has settled no sooner for it, and the figures "after settling" take the
    settle time as a time of the run). With ``start``, only samples at ``t >= start`` count
    and the result is measured from ``start`` (a recovery time). ``None`` if the last sample
    is outside the band.
    """
    t = np.asarray(t)
    e = np.abs(np.asarray(error))
    t0 = 0.0 if start is None else start
    mask = t >= t0
    t, e = t[mask], e[mask]
    if len(e) == 0:
        return None
    outside = np.flatnonzero(e > band)
    if len(outside) == 0:
        return float(t[0] - t0)
    last = outside[-1]
    if last == len(e) - 1:
        return None
    return float(t[last + 1] - t0)


def overshoot_pct(response: Trace, target: float) -> float:
    """Peak overshoot of a step response from 0 to ``target`` [%] (0 if none)."""
    peak = np.max(np.asarray(response) * np.sign(target))
    return float(max(0.0, (peak - abs(target)) / abs(target) * 100.0))


def first_time_within(t: Trace, error: Trace, band: float) -> float | None:
    """First time ``|error| <= band`` [s], or ``None``."""
    hit = np.flatnonzero(np.abs(np.asarray(error)) <= band)
    return float(np.asarray(t)[hit[0]]) if len(hit) else None


def arrival_time(t: Trace, response: Trace, target: float,
                 fraction: float = 0.02) -> float | None:
    """First time the response comes within ``fraction`` of the step ``target`` [s]."""
    return first_time_within(t, np.asarray(response) - target, fraction * abs(target))


def reaching_time(t: Trace, surface: Trace, fraction: float = 0.01) -> float | None:
    """First time the sliding variable ``s`` falls to ``fraction`` of ``|s(0)|`` [s]."""
    s = np.asarray(surface)
    return first_time_within(t, s, fraction * abs(s[0])) if s[0] != 0.0 else 0.0


def moving_average(t: Trace, x: Trace, width: float) -> np.ndarray:
    """Centred moving average over ``width`` seconds of time: the mean of the samples within
    ``width / 2`` of each sample's time (edges use the samples there are).

    Over time, not over a count of samples: a realtime trace whose controller skipped samples
    (a busy machine) has fewer in 10 ms, and a count of 11 would then average over 15 ms or
    more. On a regular grid of period ``width / (2 n)`` both are the same ``2 n + 1`` samples.
    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    half = 0.5 * width
    slack = 1e-6 * half                   # a grid time that is half a width away counts
    c = np.concatenate(([0.0], np.cumsum(x)))
    lo = np.searchsorted(t, t - half - slack, side='left')
    hi = np.searchsorted(t, t + half + slack, side='right')
    return (c[hi] - c[lo]) / (hi - lo)


def transient_mask(t: Trace, event_times: Iterable[float], before: float = 0.5,
                   after: float = 2.0) -> np.ndarray:
    """True at samples within ``[e - before, e + after]`` of any event time ``e`` [s]."""
    t = np.asarray(t)                   # sorted sample times
    events = np.array([e for e in event_times if np.isfinite(e)], dtype=float)
    count = np.zeros(len(t) + 1, int)   # +1 where a window opens, -1 after it closes
    np.add.at(count, np.searchsorted(t, events - before, side='right'), 1)
    np.add.at(count, np.searchsorted(t, events + after, side='left'), -1)
    return np.cumsum(count[:-1]) > 0


def jitter(t: Trace, u: Trace, start: float, end: float | None = None,
           exclude: np.ndarray | None = None) -> float | None:
    """Voltage jitter [V]: half the peak-to-peak of ``u`` minus its centred 10 ms average.

    Measured over ``start <= t <= end`` (a window in steady state), leaving out the samples
    where ``exclude`` is true (transients); ``None`` if nothing is left.
    """
    t = np.asarray(t)
    u = np.asarray(u)
    residual = u - moving_average(t, u, JITTER_AVERAGE_S)
    mask = (t >= start) & (t <= (t[-1] if end is None else end))
    # Leave out the edges of the window, where the average is one-sided.
    mask &= (t >= t[0] + JITTER_AVERAGE_S) & (t <= t[-1] - JITTER_AVERAGE_S)
    if exclude is not None:
        mask &= ~np.asarray(exclude)
    if not np.any(mask):
        return None
    r = residual[mask]
    return float(0.5 * (np.max(r) - np.min(r)))


def max_abs_after(t: Trace, x: Trace, start: float | None) -> float | None:
    """Largest ``|x|`` at ``t >= start``, or ``None`` if ``start`` is ``None``."""
    if start is None:
        return None
    t = np.asarray(t)
    sel = np.abs(np.asarray(x))[t >= start]
    return float(np.max(sel)) if len(sel) else None


def saturation_fraction(command: Trace, limit: float) -> float:
    """Fraction of samples whose command exceeds the clamp ``limit`` [V] (0 if no clamp)."""
    if limit <= 0.0:
        return 0.0
    return float(np.mean(np.abs(np.asarray(command)) > limit))


def peak_abs(x: Trace) -> float:
    """Largest absolute value of a trace."""
    return float(np.max(np.abs(np.asarray(x))))


def tracking_summary(t_kin: Trace, x_error: Trace, y_error: Trace, heading_error: Trace,
                     t_motor: Trace, voltage: np.ndarray, command: np.ndarray,
                     wheel_speed: np.ndarray, voltage_limit: float,
                     event_times: Iterable[float] = (), position_band: float = 0.01,
                     heading_band: float = 0.01) -> dict[str, Any]:
    """Metrics of a tracking run, keyed as in the JSON reports.

    Parameters
    ----------
    t_kin, x_error, y_error, heading_error : array
        Odometry-rate times [s] and tracking errors [m, m, rad].
    t_motor : array
        Motor-rate times [s].
    voltage, command, wheel_speed : array, shape (n, 2)
        Applied and commanded (before the clamp) voltages [V] and wheel speeds [rad/s],
        columns left and right.
    voltage_limit : float
        Clamp [V]; 0 = none.
    event_times : sequence of float
        Times where the reference changes curvature or acceleration [s] (``Path.event_times``).

    Notes
    -----
    ``voltage_jitter_V`` is the chattering in steady state: over the second half of the run
    (or from one second after the last error settled, if later), leaving out 0.5 s before to
    2 s after each reference event. There the wheels must change speed (a line-to-arc junction
    is a step in curvature) and the voltage has a transient, not chatter: that is reported as
    ``voltage_ripple_V``, the same residual over everything from one second after settling.
    ``transient_ripple_V`` is the same residual over the whole run from ``TRANSIENT_FROM_S``
    on, the start and every junction included: chattering in manoeuvres, which the two others
    do not see.
    """
    settle = {'x': settle_time(t_kin, x_error, position_band),
              'y': settle_time(t_kin, y_error, position_band),
              'theta': settle_time(t_kin, heading_error, heading_band)}
    settled = all(v is not None for v in settle.values())
    window = 0.5 * (t_motor[0] + t_motor[-1])
    after_settle = window
    if settled:
        after_settle = max(v for v in settle.values() if v is not None) + 1.0
        window = max(window, after_settle)
    transients = transient_mask(t_motor, event_times)
    voltage = np.asarray(voltage)
    command = np.asarray(command)
    sides = ('left', 'right')
    return {
        'settle_time_s': settle,
        'in_band_until_end': settled,
        'max_abs_error_after_settle': {
            'x': max_abs_after(t_kin, x_error, settle['x']),
            'y': max_abs_after(t_kin, y_error, settle['y']),
            'theta': max_abs_after(t_kin, heading_error, settle['theta'])},
        'peak_abs_voltage_V': {s: peak_abs(voltage[:, i]) for i, s in enumerate(sides)},
        'peak_command_voltage_V': {s: peak_abs(command[:, i]) for i, s in enumerate(sides)},
        'voltage_jitter_V': {s: jitter(t_motor, voltage[:, i], window, exclude=transients)
                             for i, s in enumerate(sides)},
        'voltage_ripple_V': {s: jitter(t_motor, voltage[:, i], after_settle)
                             for i, s in enumerate(sides)},
        'transient_ripple_V': {s: jitter(t_motor, voltage[:, i], TRANSIENT_FROM_S)
                               for i, s in enumerate(sides)},
        'saturation_fraction': saturation_fraction(command, voltage_limit),
        'peak_wheel_speed_rad_s': peak_abs(wheel_speed),
    }


def speed_summary(t: Trace, speed: Trace, voltage: Trace, surface: Trace, target: float,
                  disturbance_time: float | None = None, recovery_band: float = 0.01,
                  jitter_window: tuple[float | None, float | None] = (None, None)
                  ) -> dict[str, Any]:
    """Metrics of a speed-step run of one controller, keyed as in the JSON reports.

    ``disturbance_time`` [s] is the step of (42), or ``None`` when there is none; the
    settle times, reaching and arrival are measured before it. ``jitter_window`` is
    ``(start, end)`` [s] of the steady window.
    """
    t = np.asarray(t)
    speed = np.asarray(speed)
    error = target - speed
    before = t < disturbance_time if disturbance_time is not None else np.ones(len(t), bool)
    out = {
        'overshoot_pct': overshoot_pct(speed[before], target),
        'settle_time_2pct_s': settle_time(t[before], error[before], 0.02 * abs(target)),
        'settle_time_tight_s': settle_time(t[before], error[before], 0.001 * abs(target)),
        'reaching_time_s': reaching_time(t[before], np.asarray(surface)[before]),
        'arrival_time_s': arrival_time(t[before], speed[before], target),
        'jitter_V': jitter(t, voltage, jitter_window[0], jitter_window[1])
        if jitter_window[0] is not None else None,
        'disturbance_max_error_rad_s': None,
        'recovery_time_s': None,
    }
    if disturbance_time is not None:
        out['disturbance_max_error_rad_s'] = max_abs_after(t, error, disturbance_time)
        out['recovery_time_s'] = settle_time(t, error, recovery_band, start=disturbance_time)
    return out


def settled_since(summary: dict[str, Any]) -> float | None:
    """The latest of a tracking summary's settle times [s], None unless every error settled
    and stayed in band (``tracking_summary``): where figures "after settling" start."""
    if not summary['in_band_until_end']:
        return None
    return max(summary['settle_time_s'].values())


def truth_summary(t_kin: Trace, x_error: Trace, y_error: Trace, heading_error: Trace,
                  x: Trace, y: Trace, theta: Trace, true_x: Trace, true_y: Trace,
                  true_theta: Trace, settled_at: float | None) -> dict[str, Any]:
    """Errors against the true pose, where a run has one (a simulation, the emulator, a bag
    with ``ground_truth/odom``), beside those against the pose the controller tracked.

    ``x, y, theta`` is the tracked pose (the estimate) with its errors ``x_error = x - x_ref``
    and ``heading_error = theta - theta_d``; ``true_*`` the true pose at the same times. From
    ``settled_at`` [s] on (the latest settle time; None: not settled, no figure):

    - ``true_max_position_error_m``: the largest distance of the true position from the
      reference point;
    - ``true_max_heading_error_rad``: the largest ``|theta_true - theta_d|``, the heading
      error with the controller's desired heading;
    - ``estimator_max_position_error_m``, ``estimator_max_heading_error_rad`` and their
      RMS: the estimate against the truth (over the whole run: ``estimator_*_whole_run``).
    """
    t = np.asarray(t_kin)
    dx = np.asarray(x) - np.asarray(true_x)
    dy = np.asarray(y) - np.asarray(true_y)
    dth = np.angle(np.exp(1j * (np.asarray(theta) - np.asarray(true_theta))))
    ex = np.asarray(x_error) - dx                 # true_x - x_ref
    ey = np.asarray(y_error) - dy
    eth = np.angle(np.exp(1j * (np.asarray(heading_error) - dth)))
    est = np.hypot(dx, dy)
    out: dict[str, Any] = {
        'true_max_position_error_m': None, 'true_max_heading_error_rad': None,
        'estimator_max_position_error_m': None, 'estimator_max_heading_error_rad': None,
        'estimator_rms_position_error_m': None,
        'estimator_max_position_error_whole_run_m': float(np.max(est)) if len(est) else None}
    if settled_at is None:
        return out
    sel = t >= settled_at
    if not np.any(sel):
        return out
    out['true_max_position_error_m'] = float(np.max(np.hypot(ex[sel], ey[sel])))
    out['true_max_heading_error_rad'] = float(np.max(np.abs(eth[sel])))
    out['estimator_max_position_error_m'] = float(np.max(est[sel]))
    out['estimator_max_heading_error_rad'] = float(np.max(np.abs(dth[sel])))
    out['estimator_rms_position_error_m'] = float(np.sqrt(np.mean(est[sel] ** 2)))
    return out
