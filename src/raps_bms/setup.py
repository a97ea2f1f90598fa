from glob import glob

from setuptools import find_packages, setup

package_name = 'raps_bms'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),

    ],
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
