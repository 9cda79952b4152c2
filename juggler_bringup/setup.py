from glob import glob

from setuptools import find_packages, setup

package_name = 'juggler_bringup'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
    ],
    package_data={package_name: ['models/*.xml', 'scenarios/*.yaml']},
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Juggler team',
    maintainer_email='juggler@example.org',
    description='Launcher, MCAP recorder, bag replay and run analysis for the Juggler graph.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'recorder = juggler_bringup.recorder_node:main',
            'player = juggler_bringup.player_node:main',
            'composed = juggler_bringup.composed:main',
            'juggler = juggler_bringup.cli:main',
        ],
    },
)
