from setuptools import find_packages, setup

package_name = 'mower_control'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='mower dev',
    maintainer_email='dev@mower.local',
    description='Control core and controller nodes of the lawn-mowing robot.',
    license='Apache-2.0',
    entry_points={'console_scripts': [
        'trajectory_publisher = mower_control.nodes.trajectory_publisher:main',
        'kinematic_controller = mower_control.nodes.kinematic_controller:main',
        'motor_controller = mower_control.nodes.motor_controller:main',
        'motor_exciter = mower_control.nodes.motor_exciter:main',
        'pose_estimator = mower_control.nodes.pose_estimator:main',
        'lifecycle_manager = mower_control.nodes.lifecycle_manager:main',
    ]},
)
