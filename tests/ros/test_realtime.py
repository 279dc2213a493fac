"""Realtime pacing: the graph on the wall clock keeps the tracking error bounded."""

import numpy as np

from helpers import launch


def test_realtime_pacing_for_5_s_keeps_the_circle_tracking_error_bounded(tmp_path):
    summary, traces, _ = launch(tmp_path, '--scenario', 'circle', '--pacing', 'realtime',
                                '--duration', '5')
    assert summary['graph']['pacing'] == 'realtime'
    t = traces['t_kin']
    assert t[-1] >= 2.0                           # it ran for most of the 5 s
    # Band: the circle starts 1 m off the path (y). The errors never exceed that start
    # offset, the voltage never the battery, and in the last 0.5 s x is within 5 cm, theta
    # within 0.35 rad and y has closed at least half of its initial metre. (Five Python
    # processes on two cores answer an encoder sample in 0.5 ms median, 2-3 ms at p99:
    # the loop runs with a step or two of extra delay, so the bands are wider than lockstep.)
    assert np.abs(traces['x_error']).max() <= 1.0
    assert np.abs(traces['y_error']).max() <= 1.0 + 1e-9
    assert np.abs(traces['heading_error']).max() <= np.pi
    last = t >= t[-1] - 0.5
    assert np.abs(traces['x_error'][last]).max() <= 0.05
    assert np.abs(traces['y_error'][last]).max() <= 0.5
    assert np.abs(traces['heading_error'][last]).max() <= 0.35
    assert np.abs(traces['voltage_left']).max() <= 24.0
    assert np.abs(traces['voltage_right']).max() <= 24.0
