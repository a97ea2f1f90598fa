import os
import runpy
from glob import glob

from setuptools import setup

package_name = 'raps_lockstep'


setup(
    name=package_name,
    version='0.2.0',
    # Named, not found: find_packages() skips a folder without __init__.py and installs nothing.
    packages=[package_name],
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),

    ],
    # py.typed: mypy reads this package's types when it compiles the packages that import it.
    package_data={package_name: ['py.typed']},
    ext_modules=[],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='RAPS developers',
    maintainer_email='raps@example.com',
    description='RAPS node framework: the lockstep stepping scheduler, the LockstepNode base class, ROS-parameter adapter, QoS profiles, diagnostics, the node container.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'raps_container = raps_lockstep.container:main',
        ],
    },
)
