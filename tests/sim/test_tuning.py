"""Sweeps run in parallel and pick the best point of their table; Monte Carlo cases check
bands."""

import math

import numpy as np

from mower_sim.studies.tuning import (Mismatch, check_bands, mismatch_sets, objective_of, sweep,
                                      sweep_table)


def test_a_sweep_of_8_points_runs_in_parallel_and_its_best_point_is_the_best_of_its_table():
    rows, best = sweep('circle', 'realizable',
                       ['kinematic_controller.x_error_gain=4,8',
                        'kinematic_controller.y_error_gain=4,8',
                        'motors.eso_bandwidth=40,60'], [], 'settle', workers=2)
    assert len(rows) == 8
    assert len({r['summary']['worker_pid'] for r in rows}) == 2      # two processes
    objectives = [r['objective'] for r in rows]
    assert objectives[best] == min(objectives) and math.isfinite(objectives[best])
    for r in rows:                                                    # the objective is
        s = r['summary']['settle_time_s']                            # the largest settle
        if r['summary']['in_band_until_end']:
            assert r['objective'] == max(s['x'], s['y'], s['theta'])
    table = sweep_table(rows, best, 'settle')
    assert table.count('\n') == 9 and table.splitlines()[2 + best].endswith('<- best')


def test_objective_is_infinite_for_a_run_that_leaves_the_band():
    summary = {'in_band_until_end': False, 'settle_time_s': {'x': 1, 'y': 1, 'theta': 1}}
    assert objective_of(summary, 'settle') == math.inf


def test_mismatch_cases_are_seeded_and_within_their_spreads():
    a = mismatch_sets(np.random.default_rng(3), Mismatch())
    b = mismatch_sets(np.random.default_rng(3), Mismatch())
    assert a == b
    f = a[1]
    assert 0.5 <= f['left.damping'] <= 1.5 and 0.8 <= f['right.inertia'] <= 1.2
    assert 0.9 <= f['left.torque_constant'] <= 1.0


def test_band_check_flags_each_band():
    ok = {'settle_time_s': {'x': 1.0, 'y': 2.0, 'theta': 0.5}, 'in_band_until_end': True,
          'peak_abs_voltage_V': {'left': 24.0, 'right': 3.0},
          'voltage_jitter_V': {'left': 0.01, 'right': 0.01},
          'transient_ripple_V': {'left': 0.2, 'right': 0.4}}
    assert all(check_bands('circle', ok).values())
    bad = dict(ok, settle_time_s={'x': 1.0, 'y': None, 'theta': 0.5})
    assert check_bands('circle', bad)['settle_y'] is False
    rippled = dict(ok, transient_ripple_V={'left': 0.2, 'right': 0.6})
    assert [k for k, v in check_bands('circle', rippled).items() if not v] == ['transient_ripple']


def test_a_sweep_and_a_montecarlo_on_a_dask_cluster_give_the_local_tables(capsys):
    from distributed import LocalCluster
    from mower_sim.studies.tuning import montecarlo, montecarlo_table
    grid = ['motors.eso_bandwidth=40,60']
    local_rows, local_best = sweep('circle', 'realizable', grid, [], 'settle', workers=2)
    mc_local = montecarlo(2, 2022, 2, scenarios=('circle',))
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        rows, best = sweep('circle', 'realizable', grid, [], 'settle', workers=1,
                           scheduler=cluster.scheduler_address)
        mc = montecarlo(2, 2022, 1, scenarios=('circle',), scheduler=cluster.scheduler_address)
    assert sweep_table(rows, best, 'settle') == sweep_table(local_rows, local_best, 'settle')
    assert montecarlo_table(mc, ('circle',)) == montecarlo_table(mc_local, ('circle',))
    assert capsys.readouterr().err.count('sweep: 2 / 2 runs') == 2    # progress, both ways


def test_an_unreachable_scheduler_is_a_clear_error(monkeypatch):
    import pytest
    from mower_control.errors import ParameterError
    from mower_sim.studies import tuning
    monkeypatch.setattr(tuning, 'CONNECT_TIMEOUT_S', 1.0)
    with pytest.raises(ParameterError, match='--scheduler tcp://127.0.0.1:9: no Dask'):
        tuning.run_parallel([('circle', 'realizable', [])], 1, 'sweep',
                            scheduler='tcp://127.0.0.1:9')
