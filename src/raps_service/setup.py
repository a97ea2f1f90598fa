import os
import runpy
from glob import glob

from setuptools import setup

package_name = 'raps_service'
# The models of the backward-looking engine and its step loop (the nodes, the KPIs and the numpy parts stay
# interpreted).
COMPILED = ['service_signals', 'vehicle_body', 'driveline', 'connection', 'generator', 'willans_engine',
            'powertrain', 'service_supervisor', 'day_loop']


# mypyc build of the model modules, shared with the APLA100-E's packages; colcon runs setup.py here.
MYPYC = runpy.run_path(os.path.join('..', 'mypyc_modules.py'))


setup(
    name=package_name,
    version='0.1.0',
    # Named, not found: find_packages() skips a folder without __init__.py and installs nothing.
    packages=[package_name],
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/data', glob('data/*.csv') + glob('data/*.yaml')),
    ],
    # py.typed: mypy reads this package's types when it compiles the packages that import it.
    package_data={package_name: ['py.typed']},
    # The plant's group (the generator's loss models) and the BMS's (the loop steps it natively) linked.
    ext_modules=MYPYC['compiled_modules'](package_name, COMPILED,
                                          links=[MYPYC['compiled_list']('raps_plant'),
                                                 MYPYC['compiled_list']('raps_bms')]),
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='RAPS developers',
    maintainer_email='raps@example.com',
    description='RAPS service vehicle of seed 000: backward-looking powertrain, belt and PTO generator, '
                '12 V pack, anti-idling service day, in-process engine, KPIs, plots and report.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'cycle_vehicle_node = raps_service.cycle_vehicle_node:main',
            'live_supervisor_node = raps_service.live_supervisor_node:main',
            'live_vehicle_node = raps_service.live_vehicle_node:main',
            'powertrain_node = raps_service.powertrain_node:main',
            'service_supervisor_node = raps_service.service_supervisor_node:main',
        ],
        # What a node of a service vehicle started bare takes (raps_lockstep.vehicle_defaults).
        'raps.node_parameters': [
            'service_van = raps_service.node_parameters:vehicle_sections',
            'service_truck_pto = raps_service.node_parameters:vehicle_sections',
        ],
    },
)
