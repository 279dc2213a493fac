"""The e-stop of the whole robot, on the realtime graph: a pause, never a lunge.

An operator's node (this test's) stops the robot 10 s into a realtime detour, releases the
stop button 10 s later and tries to reset the left wheel alone (refused: the robot would
pivot), then resets the robot after 20 s of standing still. Nothing of the run may exceed the
voltage of its own start, the mission may not abort, and the robot is back on its path within
the detour's settle bands.
"""

import time

import numpy as np
import rclpy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Bool, Empty
from std_srvs.srv import Trigger

from helpers import start_launch, stop
from mower_msgs_py import convert, topics
from mower_msgs_py.nodes.qos import profile
from mower_sim.offline.bands import BANDS, SETTLED_BAND

STOP_AT, RELEASE_AT, RESET_AT, END = 10.0, 20.0, 30.0, 50.0
# The one error a busy machine may make the run end with (exit 3): its record is incomplete.
MONITOR_MISSED = 'mower-launch: error: the monitor misses'
MAX_GAP_S = 0.5


class Operator:
    """The e-stop button, the reset, and the simulated time they are pressed at."""

    def __init__(self) -> None:
        rclpy.init()
        self.node = rclpy.create_node('operator')
        self.e_stop = self.node.create_publisher(Bool, topics.E_STOP, profile(topics.E_STOP))
        self.reset = self.node.create_publisher(Empty, topics.E_STOP_RESET,
                                                profile(topics.E_STOP_RESET))
        self.left_reset = self.node.create_client(Trigger, '/left_motor_controller/reset_e_stop')
        self.now = 0.0
        self.node.create_subscription(Clock, topics.CLOCK, self._clock, profile(topics.CLOCK))

    def _clock(self, msg: Clock) -> None:
        self.now = convert.to_ns(msg.clock) * 1e-9

    def until(self, t: float, timeout: float = 120.0) -> None:
        """Spin until the simulated time reaches ``t`` [s]."""
        deadline = time.monotonic() + timeout
        while self.now < t:
            assert time.monotonic() < deadline, f'simulated time stuck at {self.now:.2f} s'
            rclpy.spin_once(self.node, timeout_sec=0.01)

    def call(self, client) -> Trigger.Response:
        assert client.wait_for_service(timeout_sec=30)
        future = client.call_async(Trigger.Request())
        rclpy.spin_until_future_complete(self.node, future, timeout_sec=10)
        return future.result()

    def close(self) -> None:
        self.node.destroy_node()
        rclpy.try_shutdown()


def test_an_e_stop_pauses_the_mission_and_the_reset_resumes_it_without_a_lunge(tmp_path):
    proc, out_json, out_npz = start_launch(tmp_path, '--scenario', 'detour', '--pacing',
                                           'realtime', '--duration', str(END))
    operator = Operator()
    try:
        operator.until(STOP_AT)
        operator.e_stop.publish(Bool(data=True))
        operator.until(RELEASE_AT)
        operator.e_stop.publish(Bool(data=False))          # released, still latched
        operator.until(RELEASE_AT + 0.5)
        refused = operator.call(operator.left_reset)
        assert not refused.success and 'right wheel' in refused.message
        operator.until(RESET_AT)
        deadline = time.monotonic() + 30
        while operator.reset.get_subscription_count() < 1:   # one per process
            assert time.monotonic() < deadline
            rclpy.spin_once(operator.node, timeout_sec=0.01)
        operator.reset.publish(Empty())
        code = proc.wait(180)
        stderr = proc.stderr.read()
    finally:
        operator.close()
        stop(proc)
    errors = [line for line in stderr.splitlines() if line.startswith('mower-launch: error:')]
    if code == 3 and errors and all(e.startswith(MONITOR_MISSED) for e in errors):
        # A machine so busy that the monitor (an observer, in its own process) missed motor
        # samples: the run says its record is incomplete (exit 3). The e-stop is judged all
        # the same, on the samples recorded: a lunge lasts hundreds of them.
        import warnings
        warnings.warn(f'judged on an incomplete record: {errors[0]}')
    else:
        assert code == 0, stderr
    assert 'aborted' not in stderr
    run = dict(np.load(out_npz))
    t, tk = run['t'], run['t_kin']
    volts = np.maximum(np.abs(run['voltage_left']), np.abs(run['voltage_right']))
    start_peak = volts[t < STOP_AT].max()
    stopped = (t > STOP_AT + 0.1) & (t < RESET_AT)
    # After the reset, recorded throughout whatever the machine: no gap between the motor
    # samples the monitor kept longer than a lunge (measured on one core with 27 % missed:
    # 0.28 s). While stopped, a gap hides nothing that matters: what moved the robot shows
    # in its pose across the gap (below: under 5 mm in all; a gap of 0.53 s there on a
    # machine running four busy processes on its two cores).
    assert np.count_nonzero(stopped) > 1
    after = t >= RESET_AT
    assert np.count_nonzero(after) > 1 and np.diff(t[after]).max() <= MAX_GAP_S
    assert np.all(volts[stopped] == 0.0)                    # the one-wheel reset moved nothing
    assert volts[t >= RESET_AT].max() <= start_peak, \
        f'{volts[t >= RESET_AT].max():.2f} V after the reset, {start_peak:.2f} V at the start'
    # Both may touch the clamp; the resume drives hard for no longer than the start did
    # (measured: 1.8 s above 12 V at the start, 0.6 s after the reset; 1.3 s with a reference
    # that ran on while the robot stood, which then chased it at full speed).
    # As shares of the samples recorded in each 5 s, so that a record with gaps compares alike.
    hard = volts > 12.0
    assert hard[(t >= RESET_AT) & (t < RESET_AT + 5)].mean() <= hard[t < 5].mean() / 2
    # The robot resumes where it stands: never farther from its reference than a few cm
    # (measured 0.015 m; 1.7 m with the reference run on).
    error = np.hypot(run['x_error'], run['y_error'])
    assert error[tk >= RESET_AT].max() < 0.05
    bands = BANDS['detour']
    settled = tk > RESET_AT + max(bands.settle_x, bands.settle_y)
    assert np.abs(run['x_error'][settled]).max() <= SETTLED_BAND
    assert np.abs(run['y_error'][settled]).max() <= SETTLED_BAND
    assert np.abs(run['heading_error'][tk > RESET_AT + bands.settle_theta]).max() \
        <= SETTLED_BAND
    # The reference held while stopped: the robot resumed where it stood.
    moved = np.hypot(np.diff(run['x'][(tk > STOP_AT + 1.0) & (tk < RESET_AT)]),
                     np.diff(run['y'][(tk > STOP_AT + 1.0) & (tk < RESET_AT)]))
    assert moved.sum() < 0.005
