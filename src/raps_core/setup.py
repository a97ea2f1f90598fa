import os
import runpy
from glob import glob

from setuptools import setup

package_name = 'raps_core'
# The per-step signal classes and their row writers are compiled (mypyc); the rest stays interpreted.
COMPILED = ['signals', 'signal_rows']
# mypyc build of the model modules, shared by the packages; colcon runs setup.py here.
MYPYC = runpy.run_path(os.path.join('..', 'mypyc_modules.py'))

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
    ext_modules=MYPYC['compiled_modules'](package_name, COMPILED),
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='RAPS developers',
    maintainer_email='raps@example.com',
    description='RAPS core, no rclpy: signal dataclasses, parameter machinery, the graph wiring table, the CDR codec.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [

        ],
    },
)
