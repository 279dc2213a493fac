"""colcon builds the three packages; each executable runs from the ament index like ros2 run."""

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from helpers import CONFIG, REPO, OutputWatcher

EXECUTABLES = {'mower_control': ['trajectory_publisher', 'kinematic_controller',
                                 'motor_controller'],
               'mower_sim': ['sim_plant', 'mower_graph', 'mower-sim', 'mower-launch']}
# What each node needs besides the profile, and the line it logs once it runs.
NODES = [('mower_control', 'trajectory_publisher', 'trajectory_publisher', 'detour', 'detour:'),
         ('mower_control', 'kinematic_controller', 'kinematic_controller', 'detour',
          'kinematic controller:'),
         ('mower_control', 'motor_controller', 'left_motor_controller', 'detour', 'left wheel'),
         ('mower_sim', 'sim_plant', 'sim_plant', 'detour', 'lockstep pacing')]


def colcon_build(tmp: Path, symlink: bool) -> Path:
    colcon = Path(sys.executable).parent / 'colcon'
    cmd = [str(colcon), '--log-base', str(tmp / 'log'), 'build', '--base-paths',
           str(REPO / 'src'), '--build-base', str(tmp / 'build'), '--install-base',
           str(tmp / 'install')] + (['--symlink-install'] if symlink else [])
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=tmp, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return tmp / 'install'


@pytest.fixture(scope='module', params=[True, False], ids=['symlink', 'copy'])
def install(request, tmp_path_factory):
    return colcon_build(tmp_path_factory.mktemp('ws'), request.param), request.param


def ament_env(install_base: Path) -> dict:
    env = dict(os.environ)
    packages = ('mower_msgs_py', 'mower_control', 'mower_sim')
    env['AMENT_PREFIX_PATH'] = os.pathsep.join(str(install_base / p) for p in packages)
    return env


def test_every_executable_is_installed_at_lib_package_and_found_in_the_ament_index(install):
    base, symlink = install
    env = ament_env(base)
    code = ('import sys; from ament_index_python.packages import get_package_prefix as g; '
            'print(g(sys.argv[1]))')
    for package, exes in EXECUTABLES.items():
        prefix = subprocess.run([sys.executable, '-c', code, package], env=env,
                                capture_output=True, text=True, check=True).stdout.strip()
        assert Path(prefix) == base / package
        for exe in exes:
            path = Path(prefix) / 'lib' / package / exe
            assert path.is_file() and os.access(path, os.X_OK), path
    profile = base / 'mower_sim' / 'share' / 'mower_sim' / 'config' / 'profiles' / \
        'realizable.yaml'
    assert profile.exists()
    # --symlink-install links the sources (edits take effect); a plain build copies them.
    module = next((base / 'mower_control' / 'lib').glob('python3*/site-packages'))
    linked = (module / 'mower_control').is_symlink() or \
        (module / 'mower_control.egg-link').exists() or \
        any(p.suffix == '.egg-link' for p in module.iterdir())
    assert linked == symlink


@pytest.mark.parametrize('package, exe, name, scenario, ready', NODES,
                         ids=[n[2] for n in NODES])
def test_node_starts_with_params_files_and_stops_cleanly_on_sigint(install, package, exe,
                                                                   name, scenario, ready):
    base, _ = install
    path = base / package / 'lib' / package / exe
    cmd = [str(path), '--ros-args', '-r', f'__node:={name}', '--params-file',
           str(CONFIG / 'profiles' / 'realizable.yaml'), '--params-file',
           str(CONFIG / 'scenarios' / f'{scenario}.yaml')]
    proc = subprocess.Popen(cmd, env=ament_env(base), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    out = OutputWatcher(proc)
    try:
        out.wait_for(ready, timeout=60)
        assert proc.poll() is None, out.text
        proc.send_signal(signal.SIGINT)
        assert proc.wait(20) == 0, out.text
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
