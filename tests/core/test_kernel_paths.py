"""The nodes run the kernels interpreted, the offline simulator compiled: same bits.

``mower_control._jit`` explains the two paths. These tests drive each kernel through a
sequence of varied inputs both ways and require exact equality of every output and of the
state the kernel updates in place, for every law and option that changes the code taken.
"""

import math
import sys

import numpy as np
import pytest

from mower_control._jit import KERNELS, compiled_loop
from mower_control.estimation import EstimatorParams
from mower_control.estimation.filter import OUTPUT_SIZE, position_std, smooth_output
from mower_control.estimation.history import (history_fix, history_start, history_tick,
                                              new_history)
from mower_control.laws.kinematic_controller import (KinematicParams, kinematic_step,
                                                     new_kinematic_state)
from mower_control.paths.references import DetourParams, reference_at
from mower_control.paths.trajectory import TrajectoryParams, build_path
from mower_control.laws.speed_controller import (SpeedControllerParams, new_state,
                                                 speed_control_step)
from mower_sim.plant.plant import PlantParams, disturbance_vector, drive_plant, new_work

N = 3000
DT = 1e-3


@compiled_loop
def _speed_compiled(p, st, setpoints, speeds, accelerations, dt, out):
    for k in range(setpoints.shape[0]):
        o = speed_control_step(p, st, setpoints[k], speeds[k], accelerations[k], dt)
        for j in range(8):
            out[k, j] = o[j]


@compiled_loop
def _kinematic_compiled(p, st, inputs, dt, out):
    for k in range(inputs.shape[0]):
        o = kinematic_step(p, st, inputs[k, 0], inputs[k, 1], inputs[k, 2], inputs[k, 3],
                           inputs[k, 4], inputs[k, 5], inputs[k, 6], dt)
        for j in range(10):
            out[k, j] = o[j]


@compiled_loop
def _plant_compiled(p, state, dist, voltages, dt, work, out):
    for k in range(voltages.shape[0]):
        d = drive_plant(p, state, dist, k * dt, voltages[k, 0], voltages[k, 1],
                        voltages[k, 2], voltages[k, 3], dt, work)
        out[k, 0], out[k, 1] = d[0], d[1]
        out[k, 2:] = state


@compiled_loop
def _reference_compiled(segments, phases, times, out):
    for k in range(times.shape[0]):
        r = reference_at(segments, phases, times[k])
        for j in range(6):
            out[k, j] = r[j]


def _wavy(rng, n, scale):
    t = np.arange(n) * DT
    return scale * (np.sin(2 * np.pi * rng.uniform(0.2, 3) * t) + 0.3 * rng.standard_normal(n))


def assert_compiled(loop) -> None:
    """``loop`` ran as machine code: a numba dispatcher holding a compiled signature (with
    ``NUMBA_DISABLE_JIT=1`` it would be the Python function, and each comparison f == f)."""
    assert type(loop).__name__ == 'CPUDispatcher' and loop.signatures, loop


def test_the_nodes_do_not_import_numba():
    import subprocess
    code = ('import sys; import mower_control.nodes.motor_controller, '
            'mower_control.nodes.kinematic_controller, mower_control.nodes.trajectory_publisher, '
            'mower_control.nodes.pose_estimator, mower_sim.nodes.sim_plant; '
            'print("numba" in sys.modules)')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == 'False'


def test_every_kernel_is_a_plain_python_function():
    assert KERNELS and all(type(k).__name__ == 'function' for k in KERNELS)


@pytest.mark.parametrize('law', ['IFPRRL', 'FPRRL', 'EERL', 'PID'])
@pytest.mark.parametrize('options', [
    {},
    {'acceleration_source': 'plant', 'voltage_limit': 0.0},
    {'setpoint_filter_bandwidth': 60.0, 'setpoint_rate_limit': 200.0},
    {'setpoint_hold': 'linear', 'setpoint_filter_order': 3, 'setpoint_filter_bandwidth': 100.0,
     'setpoint_rate_limit': 20.0},
])
def test_speed_law_interpreted_equals_compiled(law, options):
    rng = np.random.default_rng(7)
    p = SpeedControllerParams(control_law=law, **options).constants(setpoint_period=0.01)
    setpoints, speeds, acc = _wavy(rng, N, 8.0), _wavy(rng, N, 7.0), _wavy(rng, N, 50.0)
    st_c, st_i = new_state(), new_state()
    out_c = np.empty((N, 8))
    _speed_compiled(p, st_c, setpoints, speeds, acc, DT, out_c)
    assert_compiled(_speed_compiled)
    out_i = np.array([speed_control_step(p, st_i, float(setpoints[k]), float(speeds[k]),
                                         float(acc[k]), DT) for k in range(N)])
    assert np.array_equal(out_c, out_i)
    assert np.array_equal(st_c, st_i)


@pytest.mark.parametrize('options', [
    {},
    {'heading_switch': 'saturation', 'differentiator_discretisation': 'euler',
     'differentiator_start': 'zero', 'heading_hold_speed': 0.01},
    {'heading_switch': 'tanh', 'position_gain_speed': 0.1},
])
def test_kinematic_law_interpreted_equals_compiled(options):
    rng = np.random.default_rng(11)
    p = KinematicParams(**options).constants()
    t = np.arange(N) * DT
    inputs = np.column_stack([
        np.cos(t) + 0.01 * rng.standard_normal(N), np.sin(t) + 0.01 * rng.standard_normal(N),
        np.mod(t + math.pi / 2 + 0.05 * rng.standard_normal(N) + math.pi, 2 * math.pi) - math.pi,
        np.cos(t), np.sin(t), t + math.pi / 2, np.full(N, 0.1)])
    st_c, st_i = new_kinematic_state(), new_kinematic_state()
    out_c = np.empty((N, 10))
    _kinematic_compiled(p, st_c, inputs, DT, out_c)
    assert_compiled(_kinematic_compiled)
    out_i = np.array([kinematic_step(p, st_i, *map(float, inputs[k]), DT) for k in range(N)])
    assert np.array_equal(out_c, out_i)
    assert np.array_equal(st_c, st_i)


def test_plant_interpreted_equals_compiled():
    rng = np.random.default_rng(3)
    params = PlantParams()
    p, dist = params.constants(), disturbance_vector(params)
    volts = np.column_stack([_wavy(rng, N, 12.0), _wavy(rng, N, 12.0),
                             0.1 * rng.standard_normal(N), 0.1 * rng.standard_normal(N)])
    st_c, st_i = params.initial_state(), params.initial_state()
    out_c = np.empty((N, 2 + st_c.size))
    _plant_compiled(p, st_c, dist, volts, DT, new_work(), out_c)
    assert_compiled(_plant_compiled)
    work, out_i = new_work(), np.empty_like(out_c)
    for k in range(N):
        out_i[k, :2] = drive_plant(p, st_i, dist, k * DT, *map(float, volts[k]), DT, work)
        out_i[k, 2:] = st_i
    assert np.array_equal(out_c, out_i)


@pytest.mark.parametrize('path, transition', [('circle', 0.0), ('detour', 0.0), ('detour', 0.2)])
def test_reference_interpreted_equals_compiled(path, transition):
    ref = build_path(TrajectoryParams(path=path,
                                      detour=DetourParams(transition_length=transition)))
    times = np.linspace(-1.0, min(ref.duration, 200.0) + 1.0, N)
    out_c = np.empty((N, 6))
    _reference_compiled(ref.segments, ref.phases, times, out_c)
    assert_compiled(_reference_compiled)
    out_i = np.array([reference_at(ref.segments, ref.phases, float(t)) for t in times])
    assert np.array_equal(out_c, out_i)


@compiled_loop
def _estimator_compiled(c, hist, s0, P0, wheels, fixes, out, pub):
    stamps, states, covs, inputs, meta, scratch = hist
    for k in range(wheels.shape[0]):
        t_ns = k * 10_000_000
        if k == 0:
            history_start(c, stamps, states, covs, inputs, meta, scratch, s0, P0, t_ns,
                          wheels[k, 0], wheels[k, 1], wheels[k, 2], 1.0)
        else:
            history_tick(c, stamps, states, covs, inputs, meta, scratch, t_ns, wheels[k, 0],
                         wheels[k, 1], wheels[k, 2], 1.0)
        if k % 10 == 8 and k > 8:
            code, d2 = history_fix(c, stamps, states, covs, inputs, meta, scratch,
                                   (k - 8) * 10_000_000, fixes[k, 0], fixes[k, 1], 1e-4, 1e-4,
                                   0.0)
            out[k, 6] = code
            out[k, 7] = d2
        smooth_output(c, pub, states[meta[1]], inputs[meta[1], 0], t_ns)
        for j in range(3):
            out[k, j] = states[meta[1], j]
            out[k, 3 + j] = pub[j]
        out[k, 8] = position_std(covs[meta[1]])


@pytest.mark.parametrize('antenna', [0.0, 0.2])
def test_pose_estimator_interpreted_equals_compiled(antenna):
    """The filter, its late-fix replay, the gate and the published pose: the same bits."""
    rng = np.random.default_rng(5)
    n = 600
    params = EstimatorParams(antenna_x=antenna, antenna_y=0.05)
    c = params.constants()
    wheels = np.column_stack([1.0 + 0.3 * np.sin(np.arange(n) * 0.01), np.full(n, 1.2),
                              0.0667 + 0.005 * rng.standard_normal(n)])
    # Fixes near the path, every fifth one thrown off by a metre (gated).
    fixes = 0.01 * rng.standard_normal((n, 2))
    fixes[::50, 0] += 1.0
    fixes[:, 0] += np.arange(n) * 0.0011
    out_c, out_i = np.zeros((n, 9)), np.zeros((n, 9))
    s0, P0 = params.initial_state()
    hist_c = new_history(params.history_ticks)
    _estimator_compiled(c, hist_c, s0.copy(), P0.copy(), wheels, fixes, out_c,
                        np.zeros(OUTPUT_SIZE))
    hist, pub = new_history(params.history_ticks), np.zeros(OUTPUT_SIZE)
    stamps, states, covs, inputs, meta, scratch = hist
    s_i, P_i = s0.copy(), P0.copy()
    for k in range(n):
        t_ns = k * 10_000_000
        if k == 0:
            history_start(c, stamps, states, covs, inputs, meta, scratch, s_i, P_i, t_ns,
                          *map(float, wheels[k]), 1.0)
        else:
            history_tick(c, stamps, states, covs, inputs, meta, scratch, t_ns,
                         *map(float, wheels[k]), 1.0)
        if k % 10 == 8 and k > 8:
            out_i[k, 6:8] = history_fix(c, stamps, states, covs, inputs, meta, scratch,
                                        (k - 8) * 10_000_000, float(fixes[k, 0]),
                                        float(fixes[k, 1]), 1e-4, 1e-4, 0.0)
        smooth_output(c, pub, states[meta[1]], float(inputs[meta[1], 0]), t_ns)
        out_i[k, :3] = states[meta[1], :3]
        out_i[k, 3:6] = pub[:3]
        out_i[k, 8] = position_std(covs[meta[1]])
    assert set(out_i[:, 6]) == {0.0, 1.0}       # both accepted and gated fixes were taken
    assert np.array_equal(out_c, out_i)
    for a, b in zip(hist_c, hist):
        assert np.array_equal(a, b)
