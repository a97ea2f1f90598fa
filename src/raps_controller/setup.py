from glob import glob

from setuptools import setup

package_name = 'raps_controller'

setup(
    name=package_name,
    version='0.1.0',
    # Named, not found: find_packages() skips a folder without __init__.py and installs nothing.
    packages=[package_name],
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/config/missions', glob('config/missions/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='RAPS developers',
    maintainer_email='raps@example.com',
    description='RAPS energy supervisor: PI speed control, rule-based power management and the mission profiles, with its node.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'energy_supervisor_node = raps_controller.energy_supervisor_node:main',
        ],
    },
)
