"""Fusing late measurements at their stamps: a history of filter states, replayed on a fix.

A GNSS fix arrives 50-100 ms after it was measured. Fused at arrival it would pull the
present pose toward where the antenna was a tenth of a second ago. Instead (as
robot_localization's ``smooth_lagged_data`` does) the filter keeps, per tick, the state, the
covariance and the inputs of that tick; a fix goes back to the newest tick at or before its
stamp, is fused there (after predicting to its stamp), and the ticks after it are re-run from
their stored inputs up to now.

Arrays (``new_history``), ``H`` ticks in a ring:

- ``stamps`` int64 (H,): tick stamps [ns];
- ``states`` (H, 6), ``covariances`` (H, 6, 6): after the tick's corrections;
- ``inputs`` (H, 4): ``[v [m/s], wheel yaw rate [rad/s], gyro [rad/s], has_gyro (0/1)]``;
- ``meta`` int64 (3,): ``[ticks held, index of the newest, stamp of the last fused fix]``.

Fixes must come in stamp order, at most one per tick interval (a receiver's rate is below the
kinematic rate): a fix stamped before the last fused one, or in the same tick interval, is
refused as out of order rather than silently undoing the other.
"""

from __future__ import annotations

import math

import numpy as np

from mower_control._jit import kernel
from mower_control.estimation.filter import (FIX_ACCEPTED, STATE_SIZE, FilterConstants,
                                             body_speed, correct_fix, correct_gyro,
                                             correct_wheel_rate, predict)

FIX_TOO_OLD = 2         # stamped before the oldest tick held
FIX_OUT_OF_ORDER = 3    # stamped before (or in the tick interval of) the last fused fix
FIX_AHEAD = 4           # stamped after the newest tick: fuse it after the next tick

M_COUNT = 0
M_HEAD = 1
M_LAST_FIX = 2
NO_FIX_YET = -(1 << 62)


def new_history(ticks: int) -> tuple[np.ndarray, ...]:
    """Empty history arrays for ``ticks`` ticks: ``(stamps, states, covariances, inputs,
    meta, scratch)``; ``scratch`` (3, 6, 6) is the kernels' working space."""
    meta = np.zeros(3, dtype=np.int64)
    meta[M_LAST_FIX] = NO_FIX_YET
    return (np.zeros(ticks, dtype=np.int64), np.zeros((ticks, STATE_SIZE)),
            np.zeros((ticks, STATE_SIZE, STATE_SIZE)), np.zeros((ticks, 4)), meta,
            np.zeros((3, STATE_SIZE, STATE_SIZE)))


@kernel
def _corrections(c: FilterConstants, s: np.ndarray, P: np.ndarray, wheel_rate: float,
                 gyro: float, has_gyro: float) -> None:
    correct_wheel_rate(c, s, P, wheel_rate)
    if has_gyro > 0.5:
        correct_gyro(c, s, P, gyro)


@kernel
def _store(stamps: np.ndarray, states: np.ndarray, covariances: np.ndarray, i: int,
           t_ns: int, s: np.ndarray, P: np.ndarray) -> None:
    stamps[i] = t_ns
    for a in range(STATE_SIZE):
        states[i, a] = s[a]
        for b in range(STATE_SIZE):
            covariances[i, a, b] = P[a, b]


@kernel
def _load(states: np.ndarray, covariances: np.ndarray, i: int, s: np.ndarray,
          P: np.ndarray) -> None:
    for a in range(STATE_SIZE):
        s[a] = states[i, a]
        for b in range(STATE_SIZE):
            P[a, b] = covariances[i, a, b]


@kernel
def history_tick(c: FilterConstants, stamps: np.ndarray, states: np.ndarray,
                 covariances: np.ndarray, inputs: np.ndarray, meta: np.ndarray,
                 scratch: np.ndarray, t_ns: int, left: float, right: float, gyro: float,
                 has_gyro: float) -> None:
    """A tick at ``t_ns`` with the wheel speeds [rad/s] and (``has_gyro`` 1) the gyro
    [rad/s] measured then: predict from the newest tick with the mean of both ticks' body
    speeds, correct with the yaw rates, store. The first tick needs ``history_start``."""
    size = stamps.shape[0]
    head = meta[M_HEAD]
    new = (head + 1) % size
    v, omega = body_speed(c, left, right)
    s = scratch[1, 0]
    P = scratch[2]
    _load(states, covariances, head, s, P)
    predict(c, s, P, 0.5 * (inputs[head, 0] + v), (t_ns - stamps[head]) * 1e-9, scratch[0])
    _corrections(c, s, P, omega, gyro, has_gyro)
    _store(stamps, states, covariances, new, t_ns, s, P)
    inputs[new, 0] = v
    inputs[new, 1] = omega
    inputs[new, 2] = gyro
    inputs[new, 3] = has_gyro
    meta[M_HEAD] = new
    meta[M_COUNT] = min(meta[M_COUNT] + 1, size)


@kernel
def history_start(c: FilterConstants, stamps: np.ndarray, states: np.ndarray,
                  covariances: np.ndarray, inputs: np.ndarray, meta: np.ndarray,
                  scratch: np.ndarray, s0: np.ndarray, P0: np.ndarray, t_ns: int,
                  left: float, right: float, gyro: float, has_gyro: float) -> None:
    """The first tick: the initial state ``s0`` and covariance ``P0`` at ``t_ns``,
    corrected by that tick's yaw rates."""
    v, omega = body_speed(c, left, right)
    _corrections(c, s0, P0, omega, gyro, has_gyro)
    _store(stamps, states, covariances, 0, t_ns, s0, P0)
    inputs[0, 0] = v
    inputs[0, 1] = omega
    inputs[0, 2] = gyro
    inputs[0, 3] = has_gyro
    meta[M_HEAD] = 0
    meta[M_COUNT] = 1
    meta[M_LAST_FIX] = NO_FIX_YET


@kernel
def history_fix(c: FilterConstants, stamps: np.ndarray, states: np.ndarray,
                covariances: np.ndarray, inputs: np.ndarray, meta: np.ndarray,
                scratch: np.ndarray, stamp: int, east: float, north: float, var_east: float,
                var_north: float, cov_en: float) -> tuple[int, float]:
    """Fuse a fix measured at ``stamp`` [ns] (see ``correct_fix``) and re-run the ticks after
    it. Returns ``(code, d2)``: ``FIX_ACCEPTED``, ``FIX_GATED``, ``FIX_TOO_OLD``,
    ``FIX_OUT_OF_ORDER`` or ``FIX_AHEAD``, and the innovation's squared Mahalanobis
    distance (``nan`` where it was not computed). Only an accepted fix changes anything."""
    size = stamps.shape[0]
    count = meta[M_COUNT]
    head = meta[M_HEAD]
    if count == 0:
        return FIX_TOO_OLD, math.nan
    if stamp > stamps[head]:
        return FIX_AHEAD, math.nan
    if stamp <= meta[M_LAST_FIX]:
        return FIX_OUT_OF_ORDER, math.nan
    j = head
    back = 0
    while stamps[j] > stamp:
        back += 1
        if back >= count:
            return FIX_TOO_OLD, math.nan
        j = (j + size - 1) % size
    if meta[M_LAST_FIX] > stamps[j]:
        return FIX_OUT_OF_ORDER, math.nan
    s = scratch[1, 0]
    P = scratch[2]
    _load(states, covariances, j, s, P)
    nxt = (j + 1) % size
    v_mid = inputs[j, 0] if j == head else 0.5 * (inputs[j, 0] + inputs[nxt, 0])
    predict(c, s, P, v_mid, (stamp - stamps[j]) * 1e-9, scratch[0])
    code, d2 = correct_fix(c, s, P, east, north, var_east, var_north, cov_en)
    if code != FIX_ACCEPTED:
        return code, d2
    meta[M_LAST_FIX] = stamp
    t_prev = stamp
    if stamp == stamps[j]:
        _store(stamps, states, covariances, j, stamp, s, P)
    i = j
    while i != head:
        nxt = (i + 1) % size
        predict(c, s, P, 0.5 * (inputs[i, 0] + inputs[nxt, 0]), (stamps[nxt] - t_prev) * 1e-9,
                scratch[0])
        _corrections(c, s, P, inputs[nxt, 1], inputs[nxt, 2], inputs[nxt, 3])
        _store(stamps, states, covariances, nxt, stamps[nxt], s, P)
        t_prev = stamps[nxt]
        i = nxt
    return FIX_ACCEPTED, d2
