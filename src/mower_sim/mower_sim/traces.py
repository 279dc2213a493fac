"""Observed traces of a run, keyed by stamp (no rclpy): what the launcher's monitor and
``mower-report`` both collect, and the arrays the metrics are computed from."""

from __future__ import annotations

import numpy as np

# The named channels of the state messages (mower_msgs_py.topics; repeated here so this
# module needs no ROS import, and checked equal by tests/ros/test_bags.py).
MOTOR_CHANNELS = ('setpoint', 'filtered_setpoint', 'speed', 'speed_error', 'surface',
                  'disturbance_estimate', 'voltage', 'command_voltage')
TRACKING_CHANNELS = ('x_error', 'y_error', 'heading_error', 'desired_heading',
                     'desired_heading_rate', 'linear_speed', 'angular_speed', 'limit_scale')
WHEELS = ('left', 'right')


class TraceSet:
    """Motor-controller states per wheel and tracking errors, each by stamp [ns]."""

    def __init__(self) -> None:
        self.motor: dict[str, dict[int, tuple]] = {w: {} for w in WHEELS}
        self.tracking: dict[int, tuple] = {}

    def add_motor(self, wheel: str, stamp: int, values) -> None:
        self.motor[wheel][stamp] = tuple(values)

    def add_tracking(self, stamp: int, values) -> None:
        self.tracking[stamp] = tuple(values)

    def arrays(self, relative: bool = False) -> dict[str, np.ndarray]:
        """Aligned arrays: the motor samples both wheels answered, and the tracking samples.

        ``relative`` measures time from the first sample (a robot's wall-clock stamps).
        """
        stamps = sorted(set(self.motor['left']) & set(self.motor['right']))
        kstamps = sorted(self.tracking)
        origin = min(stamps[:1] + kstamps[:1]) if relative and (stamps or kstamps) else 0
        out: dict[str, np.ndarray] = {
            't': (np.array(stamps, dtype=np.int64) - origin) * 1e-9}
        for wheel in WHEELS:
            rows = np.array([self.motor[wheel][s] for s in stamps]).reshape(
                -1, len(MOTOR_CHANNELS))
            for i, name in enumerate(MOTOR_CHANNELS):
                out[f'{name}_{wheel}'] = rows[:, i]
        out['t_kin'] = (np.array(kstamps, dtype=np.int64) - origin) * 1e-9
        rows = np.array([self.tracking[s] for s in kstamps]).reshape(-1, len(TRACKING_CHANNELS))
        for i, name in enumerate(TRACKING_CHANNELS):
            out[name] = rows[:, i]
        return out
