"""The figure of a streamed run (``mower-sim run --stream --plot``) is gathered in memory of
fixed size: each trace's envelope keeps every excursion however long the run, the tracked path
stays a bounded polyline, and the lawn's coverage figure is the whole run's."""

import subprocess
import sys

import numpy as np
import pytest
from PIL import Image
from scipy.spatial import cKDTree

from mower_sim.config.files import load_config
from mower_sim.offline.scenarios import run_streaming_figure
from mower_sim.offline.stream_figure import BoundedPath, TraceEnvelope
from mower_sim.reports.scenario_report import TRACKING_PANELS


def test_an_envelope_is_the_min_and_max_of_each_bucket_however_long_the_run():
    rng = np.random.default_rng(3)
    dt = 1e-3
    n = 9 * TraceEnvelope.BUCKETS + 123           # three merges: the bucket grows to 8 dt
    t = np.arange(n) * dt
    values = np.column_stack([np.sin(t * 7.0) + 0.01 * rng.standard_normal(n),
                              np.cos(t * 3.0)])
    values[4321, 0] = 30.0                        # one sample's spike
    values[n - 2, 1] = -9.0                       # and one near the end
    env = TraceEnvelope(('a', 'b'), dt)
    arrays = (env.low, env.high)
    at = 0
    for size in rng.integers(1, 3000, size=200):
        env.update(t[at:at + size], values[at:at + size])
        at += size
        if at >= n:
            break
    env.update(t[at:], values[at:])
    assert env.low is arrays[0] and env.high is arrays[1]      # the same memory throughout
    assert env.width == pytest.approx(16 * dt)
    assert env.used <= TraceEnvelope.BUCKETS
    # Each bucket against the samples that fall in it, counted apart.
    bucket = np.floor(t / env.width + 1e-9).astype(int)
    for k in range(env.used):
        inside = values[bucket == k]
        assert env.low[k].tolist() == inside.min(axis=0).tolist(), k
        assert env.high[k].tolist() == inside.max(axis=0).tolist(), k
    drawn = env.traces()
    assert drawn['a'].max() == 30.0 and drawn['b'].min() == -9.0
    assert np.all(np.diff(drawn['t']) >= 0) and drawn['t'][-1] == t[-1]


def test_a_bounded_path_stays_near_every_point_it_was_given():
    # A spiral of 30,000 points: the path outgrows its 5,000 points and thins, more than once.
    s = np.arange(30000) * 0.05
    radius = 2.0 + s / (2 * np.pi * 20)
    x, y = radius * np.cos(s / radius), radius * np.sin(s / radius)
    path = BoundedPath(spacing=0.02, points=5000)
    for k in range(0, len(s), 777):
        path.update(x[k:k + 777], y[k:k + 777])
    kept = path.points()
    doublings = np.log2(path.spacing / 0.02)
    assert len(kept) < 5000 and doublings >= 2 and doublings == round(doublings)
    assert np.hypot(*np.diff(kept, axis=0).T).min() >= path.spacing
    assert kept[0].tolist() == [x[0], y[0]]
    # Every point given lies within twice the final spacing of a kept one.
    gaps, _ = cKDTree(kept).query(np.column_stack([x, y]))
    assert gaps.max() <= 2 * path.spacing


def test_a_streamed_figure_holds_the_same_memory_for_a_longer_run_and_keeps_its_peaks():
    held = []
    for duration in (60, 600):
        config = load_config('circle', 'realizable', sets=[f'mower_sim.duration={duration}'])
        summary, figure, _ = run_streaming_figure('circle', 'realizable', config)
        traces = figure.traces()
        held.append(figure.kin.low.nbytes + figure.motor.low.nbytes + figure.path.xy.nbytes)
        # The drawn voltages reach the run's measured peaks (the first second's transient).
        for side in ('left', 'right'):
            assert np.abs(traces[f'voltage_{side}']).max() == \
                summary['peak_abs_voltage_V'][side]
        assert traces['t_kin'][-1] <= duration and traces['t'][-1] <= duration
    assert held[0] == held[1]


def test_mower_sim_stream_plot_draws_the_lawn_as_the_whole_run_does(tmp_path):
    # The same lawn run (two minutes) whole and streamed: the streamed coverage figure is
    # drawn from the run's own meter, so the mowed and missed areas are the same pixels.
    sets = ['--set', 'mower_sim.duration=120']
    for name, extra in (('whole', []), ('streamed', ['--stream'])):
        proc = subprocess.run([sys.executable, '-m', 'mower_sim.cli', 'run', 'lawn', *sets,
                               *extra, '--plot', str(tmp_path / f'{name}.png'),
                               '--json', str(tmp_path / f'{name}.json')],
                              capture_output=True, text=True, timeout=600)
        assert proc.returncode == 0, proc.stderr
    streamed = Image.open(tmp_path / 'streamed.png')
    assert tuple(streamed.text['Panels'].split('|')) == TRACKING_PANELS
    whole_cov = Image.open(tmp_path / 'whole_coverage.png')
    streamed_cov = Image.open(tmp_path / 'streamed_coverage.png')
    assert streamed_cov.text['Layers'] == whole_cov.text['Layers']
    for layer in ('lawn', 'keep-out', 'plan', 'tracked', 'mowed', 'missed',
                  'largest missed patches'):
        assert layer in streamed_cov.text['Layers'].split('|'), layer
    from test_lawn_mission import MISSED_RGB, MOWED_RGB, colour_pixels
    for rgb in (MOWED_RGB, MISSED_RGB):
        whole, stream = (colour_pixels(tmp_path / f'{n}_coverage.png', rgb)
                         for n in ('whole', 'streamed'))
        assert whole > 0.005 and stream == pytest.approx(whole, rel=0.02), (rgb, whole, stream)
