"""What the ``pose_estimator`` node decides, without ROS: when to tick, what to fuse, what to
report.

The node unpacks messages and calls ``encoders``, ``gyro`` and ``fix``; each may return the
``Published`` poses to send on ``odom``. The rules:

- **A tick** at the kinematic rate, driven by the encoder samples: in ``synchronous`` mode
  (lockstep) at every sample stamped on the tick grid, after that tick's gyro sample and every
  fix due by then (measured ``sync_fix_latency`` before it, one every ``1 / sync_fix_rate``:
  the simulated receiver sends NO_FIX messages in an outage, so each is awaited), waiting at
  most ``sync_timeout``; otherwise at the first sample one tick period after the last, with
  the mean of the gyro samples that came since (one stamped just before the last tick but
  late is in it).
- **A fix** is fused at the first tick at or after its arrival (synchronous: after
  ``sync_fix_latency``), at its stamp; one stamped after the newest tick waits for the next.
  A NO_FIX message is counted and fused as nothing; so is a fix without a usable covariance
  (``COVARIANCE_TYPE_UNKNOWN``) or with a non-finite value.
- **Refused inputs**: a non-finite or implausible wheel speed, an encoder stamp that is not
  after the last tick's, a non-finite gyro rate; counted by reason.
- A re-sent encoder sample of the last tick (lockstep) is answered with the same pose again.
"""

from __future__ import annotations

import math
from collections import Counter
from typing import NamedTuple

import numpy as np

from mower_control.estimation.estimator import Datum, EstimatorParams, PoseEstimator
from mower_control.estimation.filter import OUTPUT_SIZE, smooth_output
from mower_control.supervision.node_settings import EstimatorNodeSettings
from mower_control.supervision.blocks import ERROR, OK, WARN
from mower_msgs_py.levels import Level

# sensor_msgs/NavSatStatus and NavSatFix values, as plain numbers (the simulated receiver,
# mower_sim.plant.sensing, uses them too).
STATUS_NO_FIX = -1
STATUS_FIX = 0                # a float solution
STATUS_GBAS_FIX = 2           # RTK fixed (ground-based augmentation)
COVARIANCE_TYPE_UNKNOWN = 0
DEAD_RECKONING_AFTER_S = 1.0  # no accepted fix for this long: say so (WARN)


class Published(NamedTuple):
    """A pose for ``odom``: the continuous published pose and the filter's uncertainty."""

    stamp: int                 # [ns]
    x: float                   # [m]
    y: float
    theta: float               # [rad]
    linear_speed: float        # [m/s]
    angular_speed: float       # [rad/s]
    covariance: np.ndarray     # (6, 6) of the filter's state
    position_std: float        # [m]


class EstimatorSupervisor:
    """The pose estimator and its input rules (see the module doc)."""

    def __init__(self, params: EstimatorParams, settings: EstimatorNodeSettings) -> None:
        self.params = params
        self.settings = settings
        self.estimator = PoseEstimator(params)
        self.datum = Datum(params.datum_latitude, params.datum_longitude,
                           params.datum_altitude)
        self.tick_ns = int(round(1e9 / params.kinematic_rate))
        self.motor_ns = int(round(1e9 / settings.motor_rate))
        fix_rate = settings.sync_fix_rate
        self.fix_period_ns = int(round(1e9 / fix_rate)) if fix_rate > 0 else 0
        self.fix_latency_ns = int(round(settings.sync_fix_latency * 1e9))
        self.output = np.zeros(OUTPUT_SIZE)
        self.last_tick_ns: int | None = None
        self.last_published: Published | None = None
        self.waiting: tuple[int, float, float] | None = None    # a tick awaiting its inputs
        self.waiting_since = 0.0
        self.gyro_samples: list[tuple[int, float]] = []
        self.fixes: list[tuple[int, float, float, float, float, float]] = []
        self.fix_heard_until = -1      # newest stamp of any fix message (NO_FIX included)
        self.no_fix = 0
        self.refused: Counter[str] = Counter()
        self.late_ticks = 0            # synchronous ticks that gave up waiting
        self.last_encoder_wall: float | None = None
        self.gyro_heard = False

    def set_params(self, params: EstimatorParams) -> None:
        self.params = params
        self.estimator.set_params(params)

    # -- inputs -------------------------------------------------------------------------------
    def is_tick_candidate(self, stamp: int) -> bool:
        """Whether an encoder sample stamped ``stamp`` [ns] can matter (``encoders`` would
        not drop it for its stamp alone): a tick's, a re-sent one, or one that is early."""
        if self.last_tick_ns is None or stamp == self.last_tick_ns:
            return True
        if stamp < self.last_tick_ns:
            return True                   # to be counted as backwards
        if self.settings.synchronous:
            return stamp % self.tick_ns == 0
        return stamp - self.last_tick_ns >= self.tick_ns - self.motor_ns // 2

    def encoders(self, stamp: int, left: float, right: float, now: float) -> list[Published]:
        """An encoder sample (wheel speeds [rad/s]) at ``stamp`` [ns], ``now`` the wall
        clock [s]."""
        self.last_encoder_wall = now
        if stamp == self.last_tick_ns and self.last_published is not None:
            return [self.last_published]                 # re-sent: answer it again
        if not (math.isfinite(left) and math.isfinite(right)):
            self.refused['non_finite_speed'] += 1
            return []
        bound = self.settings.max_plausible_speed
        if bound > 0.0 and max(abs(left), abs(right)) > bound:
            self.refused['implausible_speed'] += 1
            return []
        if self.last_tick_ns is not None and stamp <= self.last_tick_ns:
            self.refused['stamp_backwards'] += 1
            return []
        if not self.is_tick_candidate(stamp):
            return []
        if self.waiting is not None and stamp > self.waiting[0]:
            return self._run_tick(*self.waiting) + self._start_tick(stamp, left, right, now)
        return self._start_tick(stamp, left, right, now)

    def gyro(self, stamp: int, rate: float) -> list[Published]:
        """A gyro sample [rad/s] (the IMU's z rate) at ``stamp`` [ns]."""
        if not math.isfinite(rate):
            self.refused['non_finite_gyro'] += 1
            return []
        self.gyro_heard = True
        if self.settings.synchronous and self.last_tick_ns is not None and \
                stamp <= self.last_tick_ns:
            return []                              # re-sent: that tick is done
        # (On the wall clock a sample that came after its tick's encoder sample goes into
        # the next tick's mean: a few milliseconds old, rather than lost.)
        if not any(s == stamp for s, _ in self.gyro_samples):
            self.gyro_samples.append((stamp, rate))
        return self._try_waiting()

    def fix(self, stamp: int, status: int, latitude: float, longitude: float,
            altitude: float, var_east: float, var_north: float, cov_en: float,
            covariance_type: int) -> list[Published]:
        """A NavSatFix's values (the node unpacks them)."""
        if stamp <= self.fix_heard_until:
            return []                              # re-sent
        self.fix_heard_until = stamp
        if status == STATUS_NO_FIX:
            self.no_fix += 1
        elif covariance_type == COVARIANCE_TYPE_UNKNOWN or not all(
                math.isfinite(v) for v in (latitude, longitude, altitude, var_east,
                                           var_north, cov_en)):
            self.refused['fix_unusable'] += 1
        else:
            east, north, _ = self.datum.to_local(latitude, longitude, altitude)
            self.fixes.append((stamp, east, north, var_east, var_north, cov_en))
        return self._try_waiting()

    def watchdog(self, now: float) -> list[Published]:
        """Wall-clock checks: a synchronous tick that waited ``sync_timeout`` goes ahead with
        what it has."""
        if self.waiting is not None and now - self.waiting_since >= self.settings.sync_timeout:
            self.late_ticks += 1
            return self._run_tick(*self.waiting)
        return []

    # -- ticks --------------------------------------------------------------------------------
    def _start_tick(self, stamp: int, left: float, right: float,
                    now: float) -> list[Published]:
        self.waiting = (stamp, left, right)
        self.waiting_since = now
        return self._try_waiting()

    def _try_waiting(self) -> list[Published]:
        if self.waiting is None or not self._inputs_in(self.waiting[0]):
            return []
        return self._run_tick(*self.waiting)

    def _fix_due(self, stamp: int) -> int | None:
        """Synchronous: the newest fix stamp due by the tick at ``stamp`` (None: none yet)."""
        if self.fix_period_ns <= 0 or stamp < self.fix_latency_ns:
            return None
        return (stamp - self.fix_latency_ns) // self.fix_period_ns * self.fix_period_ns

    def _inputs_in(self, stamp: int) -> bool:
        if not self.settings.synchronous:
            return True
        if self.settings.expect_imu and not any(s == stamp for s, _ in self.gyro_samples):
            return False
        due = self._fix_due(stamp)
        return due is None or self.fix_heard_until >= due

    def _run_tick(self, stamp: int, left: float, right: float) -> list[Published]:
        self.waiting = None
        if self.settings.synchronous:
            rates = [r for s, r in self.gyro_samples if s == stamp]
        else:
            rates = [r for s, r in self.gyro_samples if s <= stamp]
        self.gyro_samples = [(s, r) for s, r in self.gyro_samples if s > stamp]
        gyro = sum(rates) / len(rates) if rates else None
        est = self.estimator
        est.tick(stamp, left, right, gyro)
        self.last_tick_ns = stamp
        due = self._fix_due(stamp) if self.settings.synchronous else stamp
        kept = []
        for fix in self.fixes:
            if due is None or fix[0] > due or est.fix(*fix) == 'ahead':
                kept.append(fix)
        self.fixes = kept
        e = est.estimate()
        head = est.states[est.meta[1]]
        smooth_output(est.c, self.output, head, e.linear_speed, stamp)
        out = Published(stamp, float(self.output[0]), float(self.output[1]),
                        float(self.output[2]), (1.0 - e.slip) * e.linear_speed,
                        e.angular_speed, e.covariance, e.position_std)
        self.last_published = out
        return [out]

    # -- diagnostics --------------------------------------------------------------------------
    def status(self, now: float) -> tuple[Level, str, dict[str, float | int | str]]:
        """``(level, message, values)``; the worst that holds."""
        est = self.estimator
        level, message = OK, 'fusing'
        values: dict[str, float | int | str] = {
            'fixes_no_fix': self.no_fix, 'late_ticks': self.late_ticks}
        for outcome, n in est.outcomes.items():
            values[f'fixes_{outcome}'] = n
        for reason, n in self.refused.items():
            values[f'refused_{reason}'] = n
        if not est.started:
            return WARN, 'waiting for encoder samples', values
        e = est.estimate()
        values.update({'position_std_m': e.position_std,
                       'heading_std_rad': math.sqrt(max(0.0, e.covariance[2, 2])),
                       'gyro_bias_rad_s': e.gyro_bias, 'slip': e.slip,
                       'last_fix_mahalanobis_sq': est.last_d2})
        fix_age = None if est.last_fix_ns is None else (e.stamp - est.last_fix_ns) * 1e-9
        values['last_fix_age_s'] = fix_age if fix_age is not None else -1.0
        if est.outcomes['gated']:
            level, message = WARN, f'{est.outcomes["gated"]} fixes refused by the gate'
        if fix_age is None or fix_age > DEAD_RECKONING_AFTER_S:
            level = WARN
            message = ('dead reckoning: no GNSS fix yet' if fix_age is None else
                       f'dead reckoning: no GNSS fix for {fix_age:.1f} s')
        if self.settings.expect_imu and not self.gyro_heard:
            level, message = WARN, 'no IMU samples on imu/data (dead reckoning on the wheels)'
        timeout = self.settings.sensor_timeout
        if timeout > 0.0 and self.last_encoder_wall is not None and \
                now - self.last_encoder_wall > timeout:
            level, message = ERROR, f'no encoder samples for {timeout} s: no odom'
        return level, message, values
