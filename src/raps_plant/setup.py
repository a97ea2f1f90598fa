import os
import runpy
from glob import glob

from setuptools import find_packages, setup

package_name = 'raps_plant'
# The model modules (the nodes stay interpreted).
COMPILED = ['efficiency_maps', 'drive_params', 'drive_machine', 'traction_drive', 'vehicle_dynamics',
            'braking_chopper', 'diesel_generator']


# mypyc build of the model modules, shared by the three packages; colcon runs setup.py here.
MYPYC = runpy.run_path(os.path.join('..', 'mypyc_modules.py'))


setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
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
    description='RAPS plant models and nodes: vehicle longitudinal dynamics, traction drive, braking chopper, diesel generator.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'vehicle_dynamics_node = raps_plant.vehicle_dynamics_node:main',
            'traction_drive_node = raps_plant.traction_drive_node:main',
            'braking_chopper_node = raps_plant.braking_chopper_node:main',
        ],
    },
)
