from glob import glob

from setuptools import find_packages, setup

package_name = 'juggler_vision'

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
    description='Stereo ball detection, triangulation and the ball observer.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'stereo_processor = juggler_vision.stereo_processor_node:main',
            'ball_observer = juggler_vision.ball_observer_node:main',
        ],
    },
)
