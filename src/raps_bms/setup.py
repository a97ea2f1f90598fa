import os
import runpy
from glob import glob

from setuptools import find_packages, setup

package_name = 'raps_bms'
# The model modules (battery_node.py stays interpreted).
COMPILED = ['table_lookup', 'battery_pack', 'soc_covariance', 'soc_measurement', 'soc_estimator', 'soc_mixture', 'bms']


# mypyc build of the model modules, shared by the three packages; colcon runs setup.py here.
MYPYC = runpy.run_path(os.path.join('..', 'mypyc_modules.py'))


setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),

    ],
    # py.typed: mypy reads this package's types when it compiles the packages that import it.
    package_data={package_name: ['py.typed', 'data/*.csv']},
    ext_modules=MYPYC['compiled_modules'](package_name, COMPILED),
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='RAPS developers',
    maintainer_email='raps@example.com',
    description='RAPS traction pack (Li-ion eq. 6-13 and Rint) and BMS SOC estimation, with its node.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'battery_node = raps_bms.battery_node:main',
        ],
    },
)
