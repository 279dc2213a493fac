"""launch/mower.launch.py starts what mower-launch starts, for every plant, pacing, namespace and
layout (launch_ros is not installable here: the launch file runs against small stand-ins of
the launch API that record what it asks for)."""

import importlib.util
import itertools
import sys
import types
from pathlib import Path

import pytest
import yaml

from mower_sim.config.files import load_config
from mower_sim.config.layouts import LAYOUTS
from mower_sim.graph.launcher import Launch, build_parser
from mower_sim.offline.scenarios import tracking_duration

LAUNCH_FILE = Path(__file__).resolve().parents[2] / 'src/mower_sim/launch/mower.launch.py'


class Recorded:
    def __init__(self, *args, **kwargs):
        self.args, self.kwargs = args, kwargs


class LaunchConfiguration:
    def __init__(self, name):
        self.name = name

    def perform(self, context):
        return context[self.name]


@pytest.fixture(scope='module')
def launch_file():
    stubs = {'launch': ['LaunchDescription'],
             'launch.actions': ['DeclareLaunchArgument', 'OpaqueFunction',
                                'RegisterEventHandler'],
             'launch.event_handlers': ['OnShutdown'], 'launch.substitutions': [],
             'launch_ros': [], 'launch_ros.actions': ['Node']}
    saved = {name: sys.modules.get(name) for name in stubs}
    for name, classes in stubs.items():
        module = types.ModuleType(name)
        for cls in classes:
            setattr(module, cls, type(cls, (Recorded,), {}))
        sys.modules[name] = module
    sys.modules['launch.substitutions'].LaunchConfiguration = LaunchConfiguration
    spec = importlib.util.spec_from_file_location('mower_launch_file', LAUNCH_FILE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    yield module
    for name, old in saved.items():
        if old is None:
            sys.modules.pop(name, None)
        else:
            sys.modules[name] = old


def test_every_launch_argument_has_a_description(launch_file):
    described = launch_file.generate_launch_description().args[0]
    arguments = [a for a in described if type(a).__name__ == 'DeclareLaunchArgument']
    names = {a.args[0] for a in arguments}
    assert names == {'scenario', 'profile', 'pacing', 'plant', 'namespace', 'layout'}
    assert all(a.kwargs.get('description') for a in arguments)


CONTROLLERS = ['trajectory_publisher', 'kinematic_controller', 'left_motor_controller',
               'right_motor_controller']
EXECUTABLE = {'left_motor_controller': 'motor_controller',
              'right_motor_controller': 'motor_controller'}


def expected_nodes(layout, plant, namespace):
    """(executable, its nodes, namespace) per process of a layout (docs/node_graph.md,
    "Layouts"): with the simulated plant, it; without, the robot's pose estimator (in the wheel
    loop, wheels)."""
    first, wheel = CONTROLLERS[:2], CONTROLLERS[2:]
    if plant:
        wheel = wheel + ['sim_plant']
    else:
        first = [first[0], 'pose_estimator', first[1]]
    if layout == 'all':
        groups = [first + wheel]
    elif layout == 'wheels':
        if not plant:
            first, wheel = [first[0], first[2]], ['pose_estimator'] + wheel
        groups = [[n] for n in first] + [wheel]
    else:
        groups = [[n] for n in first + wheel]
    return [(EXECUTABLE.get(g[0], g[0]) if len(g) == 1 else 'mower_graph', g,
             f'/{namespace}' if namespace else None) for g in groups]


def started_nodes(nodes):
    out = []
    for node in nodes:
        ros_args, args = node.kwargs['ros_arguments'], node.kwargs['arguments']
        remaps = [ros_args[i + 1] for i, a in enumerate(ros_args) if a == '-r']
        names = args[args.index('--nodes') + 1].split(',') if '--nodes' in args else \
            [r.split(':=')[1] for r in remaps if r.startswith('__node:=')]
        ns = next((r.split(':=')[1] for r in remaps if r.startswith('__ns:=')), None)
        out.append((node.kwargs['executable'], names, ns))
    return out


@pytest.mark.parametrize('plant, pacing, namespace, layout', list(itertools.product(
    (True, False), ('lockstep', 'realtime'), ('', 'robot_1'), LAYOUTS)))
def test_the_launch_file_starts_what_mower_launch_starts(launch_file, tmp_path, plant, pacing,
                                                         namespace, layout):
    context = {'scenario': 'circle', 'profile': 'realizable', 'pacing': pacing,
               'plant': 'true' if plant else 'false', 'namespace': namespace, 'layout': layout}
    actions = launch_file._processes(context)
    nodes = [a for a in actions if type(a).__name__ == 'Node']
    managers = [n for n in nodes if n.kwargs['executable'] == 'lifecycle_manager']
    nodes = [n for n in nodes if n not in managers]
    cleanup = next(a for a in actions if type(a).__name__ == 'RegisterEventHandler')
    params_path = nodes[0].kwargs['ros_arguments'][nodes[0].kwargs['ros_arguments']
                                                   .index('--params-file') + 1]
    started = yaml.safe_load(Path(params_path).read_text())
    cleanup.args[0].kwargs['on_shutdown']()                 # the file goes with the launch
    assert not Path(params_path).exists()

    argv = ['--scenario', 'circle', '--pacing', pacing, '--layout', layout]
    argv += ['--namespace', namespace] if namespace else []
    argv += [] if plant else ['--no-plant']
    args = build_parser().parse_args(argv)
    config = load_config('circle', 'realizable')
    plan = Launch(args).write_parameters(config, tmp_path / 'parameters.yaml',
                                         tracking_duration(config))
    expected = plan.parameters
    # The one difference: mower-launch's own monitor, which the plant waits for.
    assert expected['/**/sim_plant']['ros__parameters'].pop('observers') == 1
    assert started['/**/sim_plant']['ros__parameters'].pop('observers') == 0
    assert started == expected
    # Written out here, not taken from the launcher: each layout's processes and their nodes.
    assert started_nodes(nodes) == expected_nodes(layout, plant, namespace)
    ours = [(n.kwargs['package'], n.kwargs['executable'], n.kwargs['arguments'],
             [params_path if a == params_path else a for a in n.kwargs['ros_arguments']])
            for n in nodes]
    theirs = []
    for proc, arguments in plan.processes:
        arguments = [params_path if a == str(tmp_path / 'parameters.yaml') else a
                     for a in arguments]
        split = arguments.index('--ros-args')
        theirs.append((proc.package, proc.executable, arguments[:split],
                       arguments[split + 1:]))
    assert ours == theirs
    # The managed nodes alone in their processes: started unconfigured, brought up in order
    # by the lifecycle manager (in a composed process they bring themselves up).
    managed = [n for n in ('pose_estimator', 'kinematic_controller', 'left_motor_controller',
                           'right_motor_controller')
               if [n] in [names for _, names, _ in expected_nodes(layout, plant, namespace)]]
    assert list(plan.managed) == managed
    for name in managed:
        assert started[f'/**/{name}']['ros__parameters']['autostart'] is False
    if managed:
        (manager,) = managers
        ros = manager.kwargs['ros_arguments']
        assert ros[:2] == ['-p', f'node_names:=[{",".join(managed)}]']
        assert ros[2:] == (['-r', f'__ns:=/{namespace}'] if namespace else [])
    else:
        assert managers == []
    motor = started['/**/left_motor_controller']['ros__parameters']
    assert motor['use_sim_time'] is plant
    assert motor['synchronous'] is (plant and pacing == 'lockstep')
    assert (motor['feedback_timeout'] > 0.0) is not (plant and pacing == 'lockstep')
