import glob
import os

from setuptools import find_packages, setup

package_name = 'mower_sim'
# The shared YAML scenarios and profiles live at the repository root (config/, reached through
# the symlink src/mower_sim/config); they are installed with this package so an installed
# workspace finds them in share/mower_sim/config. Paths stay inside the package folder, so
# colcon's --symlink-install links them from the build folder without escaping it.
config_root = 'config'


def config_files():
    out = []
    for folder in sorted({os.path.dirname(p) for p in
                          glob.glob(os.path.join(config_root, '**', '*.yaml'), recursive=True)}):
        rel = os.path.relpath(folder, config_root)
        out.append((os.path.normpath(os.path.join('share', package_name, 'config', rel)),
                    sorted(glob.glob(os.path.join(folder, '*.yaml')))))
    return out


setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/launch', ['launch/mower.launch.py']),
    ] + config_files(),
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='mower dev',
    maintainer_email='dev@mower.local',
    description='Simulated plant and offline simulator of the lawn-mowing robot.',
    license='Apache-2.0',
    entry_points={'console_scripts': [
        'mower-sim = mower_sim.cli:main',
        'mower-launch = mower_sim.graph.launcher:main',
        'mower-report = mower_sim.reports.report_bag:main',
        'mower-calibrate = mower_sim.calibration.calibrate:main',
        'sim_plant = mower_sim.nodes.sim_plant:main',
        'mower_graph = mower_sim.nodes.mower_graph:main',
        'hardware_emulator = mower_sim.nodes.hardware_emulator:main',
    ]},
)
