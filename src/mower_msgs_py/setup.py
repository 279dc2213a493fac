from setuptools import find_packages, setup

package_name = 'mower_msgs_py'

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
    description='Topic names, QoS, frames and message conversions of the mower node suite.',
    license='Apache-2.0',
    entry_points={'console_scripts': []},
)
