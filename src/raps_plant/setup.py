import os
import sys
from glob import glob

from setuptools import find_packages, setup

package_name = 'raps_plant'
# The model modules (the nodes, lockstep.py, msg_conversion.py and parameters.py stay interpreted).
COMPILED = ['signals', 'efficiency_maps', 'traction_drive', 'vehicle_dynamics', 'braking_chopper',
                  'diesel_generator']


def compiled_modules(package, modules):
    """mypyc extensions of ``package``'s model modules, or none (then they install as plain Python).

    scripts/setup installs mypy into .venv before colcon builds, so the in-process engine and the nodes
    run the compiled modules; the same source runs interpreted where mypyc is missing or RAPS_MYPYC=0.
    Only a build runs mypyc: colcon also evaluates this file to read the package's metadata. The C
    sources and mypy's cache go under setup.py's --build-base, away from the source tree.
    """
    args = sys.argv[1:]
    building = {'build', 'build_ext', 'install', 'bdist_wheel'} & set(args)
    if os.environ.get('RAPS_MYPYC', '1') == '0' or not building:
        return []
    try:
        from mypyc.build import mypycify
    except ImportError:
        print(f'{package}: mypyc is not installed; installing plain Python modules', file=sys.stderr)
        return []
    build_base = 'build'
    for i, arg in enumerate(args):
        if arg == '--build-base' and i + 1 < len(args):
            build_base = args[i + 1]
        elif arg.startswith('--build-base='):
            build_base = arg.split('=', 1)[1]
    target = os.path.join(build_base, 'mypyc')
    # --ignore-missing-imports: PyYAML has no type information (its import is typed Any).
    return mypycify(['--ignore-missing-imports', '--cache-dir', os.path.join(target, 'mypy_cache')]
                    + [f'{package}/{name}.py' for name in modules],
                    target_dir=target, group_name=package)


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
    package_data={package_name: ['py.typed']},
    ext_modules=compiled_modules(package_name, COMPILED),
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
