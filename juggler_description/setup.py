from glob import glob

from setuptools import find_packages, setup

package_name = 'juggler_description'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        # the usual *_description layout for ROS tools; the Python code reads its package copy
        ('share/' + package_name + '/config', glob(package_name + '/config/*.yaml')),
        ('share/' + package_name + '/models', glob(package_name + '/models/*.xml')),
    ],
    package_data={package_name: ['config/*.yaml', 'models/*.xml']},
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='Juggler team',
    maintainer_email='juggler@example.org',
    description='The Juggler arms as data and plain numpy (no ROS): datasheets, forward '
                'kinematics, striker surfaces, MJCF robot files.',
    license='Apache-2.0',
)
