"""The control core and the simulator core import no rclpy and no message types."""

import pkgutil
import subprocess
import sys

import mower_control
import mower_sim

ROS_FACING = {'mower_control.nodes', 'mower_sim.nodes', 'mower_sim.graph.launcher',
              'mower_sim.studies.graph_bench'}


def core_modules():
    for package in (mower_control, mower_sim):
        for info in pkgutil.walk_packages(package.__path__, package.__name__ + '.'):
            if not any(info.name == p or info.name.startswith(p + '.') for p in ROS_FACING):
                yield info.name


def test_no_core_module_imports_rclpy_or_messages():
    modules = sorted(core_modules())
    assert 'mower_control.laws.speed_controller' in modules
    assert 'mower_sim.offline.simulator' in modules
    code = ('import sys, importlib\n'
            f'for m in {modules!r}: importlib.import_module(m)\n'
            'bad = sorted(m for m in sys.modules if m.split(".")[0] in '
            '("rclpy", "std_msgs", "sensor_msgs", "nav_msgs", "geometry_msgs"))\n'
            'print(bad)\n')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == '[]'


def test_the_interface_package_outside_its_nodes_subpackage_imports_no_rclpy():
    import mower_msgs_py
    modules = [i.name for i in pkgutil.walk_packages(mower_msgs_py.__path__, 'mower_msgs_py.')
               if not i.name.startswith('mower_msgs_py.nodes')]
    assert 'mower_msgs_py.topics' in modules and 'mower_msgs_py.convert' in modules
    code = ('import sys, importlib\n'
            f'for m in {modules!r}: importlib.import_module(m)\n'
            'print(sorted(m for m in sys.modules if m.split(".")[0] == "rclpy"))\n')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == '[]'
