"""A robot's own sensing, simulated: RTK-GNSS fixes, a gyro, and the truth they come from.

With ``sensing.enabled`` the simulated plant (``sim_plant`` and the offline simulator alike)
no longer hands the controllers its true pose. It publishes what a mower's sensors give, and
the pose estimator (``mower_control.estimation``) makes ``odom`` of them:

- **GNSS** (``gnss/fix``, sensor_msgs/NavSatFix): the antenna, ``(antenna_x, antenna_y)`` in
  ``base_link``, measured every ``1 / gnss_rate`` on the tick grid with ``gnss_noise`` per
  axis (RTK fixed), stamped when measured and delivered ``gnss_latency`` later, as latitude
  and longitude about the datum (WGS-84, ``pymap3d``). Episodes (each off by default): a
  float solution (``float_*``: decimetres, reported with its covariance), an outage
  (``outage_*``: status NO_FIX, no position, as receivers report under trees) and one
  multipath jump (``multipath_*``: a fix that many metres off, reported as fixed).
- **Gyro** (``imu/data``, sensor_msgs/Imu): the body's yaw rate every tick, plus a bias that
  starts at ``gyro_bias`` and walks, plus white noise.
- **Slip** is the plant's (``PlantParams.slip``): the body moves at ``1 - slip`` of what the
  wheels' speeds say, which the encoders cannot see.
- **The truth** (``ground_truth/odom``) for scoring; no controller reads it.

Every random number comes from ``SensorNoise`` streams, random access by sample number, seeded
by ``seed``: the graph and the offline simulator draw the same numbers in any order.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from mower_control._jit import kernel
from mower_control.estimation.estimator import datum_altitude, datum_latitude, datum_longitude
from mower_control.supervision.estimator_supervisor import (STATUS_FIX, STATUS_GBAS_FIX,
                                                            STATUS_NO_FIX)
from mower_control.parameters import check_fields, spec

NOISE_BLOCK = 4096
# Streams: seeded as [seed, SENSOR_KEY, stream, block], never equal to the disturbance
# noise's [seed, wheel, block] (mower_sim.plant.disturbances), so one seed may serve both.
SENSOR_KEY = 0x5E45
STREAM_GYRO = 1
STREAM_BIAS = 2
STREAM_FIX = 3


@dataclass(frozen=True)
class SensingParams:
    """What the simulated robot's sensors report (``sim_plant``'s ``sensing`` group)."""

    enabled: bool = spec(False, unit='-', read_only=True,
                         description='Publish GNSS, gyro and the true pose instead of the '
                                     'true pose on odom (the pose estimator makes odom).')
    seed: int = spec(7, unit='-', low=0, high=2 ** 31 - 1, read_only=True,
                     description='Seed of every sensor noise stream.')
    gnss_rate: float = spec(10.0, unit='Hz', low=0.1, high=100.0, read_only=True,
                            description='Rate of the GNSS fixes (on the kinematic tick grid).')
    gnss_latency: float = spec(0.08, unit='s', low=0.0, high=1.0, read_only=True,
                               description='Delay from a fix\'s measurement (its stamp) to '
                                           'its arrival.')
    gnss_noise: float = spec(0.01, unit='m', low=0.0, high=100.0, read_only=True,
                             description='Standard deviation per horizontal axis of a fixed '
                                         'RTK solution.')
    antenna_x: float = spec(0.2, unit='m', low=-10.0, high=10.0, read_only=True,
                            description='The antenna forward of base_link (true lever arm).')
    antenna_y: float = spec(0.0, unit='m', low=-10.0, high=10.0, read_only=True,
                            description='The antenna left of base_link (true lever arm).')
    float_start: float = spec(0.0, unit='s', low=0.0, high=1e7, read_only=True,
                              description='Start of a float-solution episode.')
    float_duration: float = spec(0.0, unit='s', low=0.0, high=1e7, read_only=True,
                                 description='Length of the float episode; 0 = none.')
    float_noise: float = spec(0.3, unit='m', low=0.0, high=100.0, read_only=True,
                              description='Standard deviation per axis of a float solution.')
    outage_start: float = spec(0.0, unit='s', low=0.0, high=1e7, read_only=True,
                               description='Start of a GNSS outage (NO_FIX).')
    outage_duration: float = spec(0.0, unit='s', low=0.0, high=1e7, read_only=True,
                                  description='Length of the outage; 0 = none.')
    multipath_time: float = spec(-1.0, unit='s', low=-1.0, high=1e7, read_only=True,
                                 description='Time of the one fix thrown off by multipath; '
                                             'negative = none.')
    multipath_offset: float = spec(1.0, unit='m', low=-1e3, high=1e3, read_only=True,
                                   description='How far east that fix is off (reported as an '
                                               'RTK fix with its usual covariance).')
    gyro_noise: float = spec(0.005, unit='rad/s', low=0.0, high=10.0, read_only=True,
                             description='Standard deviation of one gyro sample.')
    gyro_bias: float = spec(0.01, unit='rad/s', low=-1.0, high=1.0, read_only=True,
                            description='Gyro bias at the start.')
    gyro_bias_walk: float = spec(1e-4, unit='rad/s/sqrt(s)', low=0.0, high=1.0,
                                 read_only=True, description='Random-walk density of the bias.')
    datum_latitude: float = datum_latitude()
    datum_longitude: float = datum_longitude()
    datum_altitude: float = datum_altitude()

    def __post_init__(self) -> None:
        check_fields(self)

    def fix_every(self, motor_rate: float) -> int:
        """Plant steps between two fixes."""
        return int(round(motor_rate / self.gnss_rate))

    def latency_steps(self, motor_rate: float) -> int:
        """Plant steps from a fix's measurement to its arrival."""
        return int(round(self.gnss_latency * motor_rate))

    def check_rates(self, motor_rate: float, kinematic_rate: float) -> None:
        """A fix is measured on a tick: its period must be a whole number of ticks."""
        from mower_control.errors import ParameterError
        ratio = kinematic_rate / self.gnss_rate
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ParameterError(f'sensing.gnss_rate = {self.gnss_rate} Hz must divide '
                                 f'kinematic_rate = {kinematic_rate} Hz')


class SensorNoise:
    """Standard normal samples of one stream, by sample number (blocks seeded by number)."""

    def __init__(self, seed: int, stream: int) -> None:
        self._key = (seed, SENSOR_KEY, stream)
        self._cache: dict[int, np.ndarray] = {}

    def _block(self, index: int) -> np.ndarray:
        block = self._cache.get(index)
        if block is None:
            seq = np.random.SeedSequence([*self._key, index])
            block = np.random.Generator(np.random.PCG64(seq)).standard_normal(NOISE_BLOCK)
            if len(self._cache) > 4:
                self._cache.clear()
            self._cache[index] = block
        return block

    def sample(self, k: int) -> float:
        return float(self._block(k // NOISE_BLOCK)[k % NOISE_BLOCK])

    def range(self, start: int, count: int) -> np.ndarray:
        first, last = start // NOISE_BLOCK, (start + count - 1) // NOISE_BLOCK
        blocks = np.concatenate([self._block(b) for b in range(first, last + 1)])
        offset = start - first * NOISE_BLOCK
        return blocks[offset:offset + count]


class Fix(NamedTuple):
    """One GNSS message as the receiver reports it (local ENU before the geodetic step)."""

    stamp: int            # measurement time [ns]
    arrival_step: int     # plant step at which it is published
    status: int           # STATUS_*
    east: float           # antenna [m] (nan with NO_FIX)
    north: float
    variance: float       # reported per-axis variance [m^2]


class Gnss:
    """The simulated receiver: ``measure(j, ...)`` gives fix number ``j`` (measured at step
    ``j * fix_every``)."""

    def __init__(self, params: SensingParams, motor_rate: float) -> None:
        self.p = params
        self.period_ns = int(round(1e9 / motor_rate))
        self.every = params.fix_every(motor_rate)
        self.latency = params.latency_steps(motor_rate)
        self.noise = SensorNoise(params.seed, STREAM_FIX)

    def measure(self, j: int, x: float, y: float, theta: float) -> Fix:
        """Fix ``j`` of the antenna when base_link is at ``(x, y, theta)``."""
        p = self.p
        step = j * self.every
        stamp = step * self.period_ns
        t = stamp * 1e-9
        arrival = step + self.latency
        if p.outage_duration > 0.0 and p.outage_start <= t < p.outage_start + p.outage_duration:
            return Fix(stamp, arrival, STATUS_NO_FIX, math.nan, math.nan, math.nan)
        std, status = p.gnss_noise, STATUS_GBAS_FIX
        if p.float_duration > 0.0 and p.float_start <= t < p.float_start + p.float_duration:
            std, status = p.float_noise, STATUS_FIX
        c, s = math.cos(theta), math.sin(theta)
        east = x + c * p.antenna_x - s * p.antenna_y + std * self.noise.sample(2 * j)
        north = y + s * p.antenna_x + c * p.antenna_y + std * self.noise.sample(2 * j + 1)
        if p.multipath_time >= 0.0 and abs(t - p.multipath_time) < 0.5 * self.every * \
                self.period_ns * 1e-9:
            east += p.multipath_offset
        return Fix(stamp, arrival, status, east, north, std * std)


class Gyro:
    """The simulated gyro: ``sample(i, rate)`` for tick ``i`` at true yaw rate ``rate``; the
    bias walks tick by tick (call in tick order)."""

    def __init__(self, params: SensingParams, kinematic_rate: float) -> None:
        self.p = params
        self.walk = bias_walk_per_tick(params, kinematic_rate)
        self.white = SensorNoise(params.seed, STREAM_GYRO)
        self.steps = SensorNoise(params.seed, STREAM_BIAS)
        self.bias = params.gyro_bias
        self.next = 0

    def sample(self, i: int, rate: float) -> float:
        if i != self.next:
            raise ValueError(f'gyro tick {i} out of order (expected {self.next})')
        if i > 0:
            self.bias = gyro_bias_step(self.bias, self.walk, self.steps.sample(i))
        self.next = i + 1
        return gyro_reading(rate, self.bias, self.p.gyro_noise, self.white.sample(i))


def bias_walk_per_tick(params: SensingParams, kinematic_rate: float) -> float:
    """Standard deviation of the bias's step from one tick to the next [rad/s]."""
    return params.gyro_bias_walk * math.sqrt(1.0 / kinematic_rate)


@kernel
def gyro_bias_step(bias: float, walk: float, n: float) -> float:
    """The bias one tick later [rad/s]: a random walk."""
    return bias + walk * n


@kernel
def gyro_reading(rate: float, bias: float, noise_std: float, n: float) -> float:
    """What the gyro reads [rad/s] at true yaw rate ``rate`` with its bias and noise."""
    return rate + bias + noise_std * n
