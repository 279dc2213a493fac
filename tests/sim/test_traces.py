"""The monitor's trace store: numeric arrays in chunks, bounded bytes per sample."""

import numpy as np

from mower_sim.records.traces import MOTOR_CHANNELS, TRACKING_CHANNELS, ChannelStore, TraceSet

P = 1_000_000


def test_a_run_of_samples_costs_at_most_16_bytes_per_channel_per_sample():
    # Ten minutes of a 1 kHz motor loop and its 100 Hz tracking, as the monitor gets them.
    traces = TraceSet()
    steps = 600_000
    values = np.arange(len(MOTOR_CHANNELS), dtype=float)
    kin = np.arange(len(TRACKING_CHANNELS), dtype=float)
    for k in range(steps):
        traces.add_motor('left', k * P, values)
        traces.add_motor('right', k * P, values)
        if k % 10 == 0:
            traces.add_tracking(k * P, kin)
    channels = 2 * steps * len(MOTOR_CHANNELS) + steps // 10 * len(TRACKING_CHANNELS)
    per_channel = traces.nbytes / channels
    assert per_channel <= 16.0, per_channel
    assert per_channel >= 9.0           # 8 bytes a value and 8 a stamp per 8 channels


def test_rows_come_back_aligned_by_stamp_with_repeats_kept_once():
    traces = TraceSet()
    n = len(MOTOR_CHANNELS)
    for k in (0, 1, 2, 3):
        traces.add_motor('left', k * P, [float(k)] * n)
    for k in (0, 1, 1, 3):              # right misses step 2 and repeats step 1
        traces.add_motor('right', k * P, [10.0 + k] * n)
    traces.add_tracking(0, [0.5] * len(TRACKING_CHANNELS))
    out = traces.arrays()
    np.testing.assert_array_equal(out['t'], [0.0, 0.001, 0.003])
    np.testing.assert_array_equal(out['voltage_left'], [0.0, 1.0, 3.0])
    np.testing.assert_array_equal(out['voltage_right'], [10.0, 11.0, 13.0])
    assert traces.motor['right'].repeated == 1
    assert traces.complete_until() == 0 and traces.latest_time() == 0.003
    assert traces.states_lost() == 10        # right's sequence says 13 states, 3 held
    assert traces.states_lost(from_first=True) == 1     # 10 ... 13 offered, 3 held


def test_a_store_spans_chunks_without_losing_or_reordering_rows():
    store = ChannelStore(2, chunk=3)
    for k in range(10):
        assert store.append(k, (k, -k))
    assert not store.append(9, (0, 0))
    np.testing.assert_array_equal(store.stamps(), np.arange(10))
    np.testing.assert_array_equal(store.columns()[1], -np.arange(10))
    assert store.nbytes == 4 * 3 * (8 + 16)       # four chunks of three rows
    ks, neg = store.columns(release=True)
    np.testing.assert_array_equal(ks, np.arange(10))
    np.testing.assert_array_equal(neg, -np.arange(10))
    assert store.nbytes == 0 and len(store) == 0  # released once copied


def test_rows_taken_chunk_by_chunk_are_the_whole_run_s_and_leave_only_the_rest_held():
    from hypothesis import given, settings, strategies as st

    @settings(max_examples=30, deadline=None)
    @given(st.lists(st.integers(0, 40), min_size=1, max_size=8), st.integers(1, 5))
    def check(cuts, chunk):
        def filled():
            traces = TraceSet()
            traces.motor = {w: ChannelStore(len(MOTOR_CHANNELS), chunk=chunk)
                            for w in ('left', 'right')}
            traces.tracking = ChannelStore(len(TRACKING_CHANNELS), chunk=chunk)
            n = len(MOTOR_CHANNELS)
            for k in range(40):
                if k != 7:
                    traces.add_motor('left', k * P, [float(k)] * (n - 1) + [k + 1.0])
                traces.add_motor('right', k * P, [-float(k)] * (n - 1) + [k + 1.0])
                if k % 3 == 0:
                    traces.add_tracking(k * P, [float(k)] * len(TRACKING_CHANNELS))
            return traces
        whole = filled().arrays()
        streamed = filled()
        pieces = [streamed.take_until(c * P) for c in sorted(cuts)]
        pieces.append(streamed.take_until(10 ** 18))
        for key, column in whole.items():
            np.testing.assert_array_equal(np.concatenate([p[key] for p in pieces]), column)
        assert all(len(s) == 0 for s in (*streamed.motor.values(), streamed.tracking))
        assert streamed.states_lost() == 1                  # left's step 7, still counted
    check()


def test_traces_written_chunk_by_chunk_load_as_the_whole_run_s(tmp_path):
    from mower_sim.records.traces import TraceFile
    traces = TraceSet()
    n = len(MOTOR_CHANNELS)
    for k in range(30000):
        traces.add_motor('left', k * P, [float(k)] * n)
        traces.add_motor('right', k * P, [-float(k)] * n)
        if k % 10 == 0:
            traces.add_tracking(k * P, [k * 0.5] * len(TRACKING_CHANNELS))
            traces.add_truth(k * P, 1.0, 2.0, 0.1)
    import copy
    expected = copy.deepcopy(traces).arrays()
    out = TraceFile(str(tmp_path / 'run.npz'))
    for cut in (1000, 12345, 29999):
        out.add(traces.take_until(cut * P))
    out.close()
    got = dict(np.load(tmp_path / 'run.npz'))
    assert set(got) == set(expected)
    for key in expected:
        np.testing.assert_array_equal(got[key], expected[key])
    assert [p.name for p in tmp_path.iterdir()] == ['run.npz']     # nothing left beside it
