from setuptools import find_packages, setup

package_name = 'juggler_control'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Juggler team',
    maintainer_email='juggler@example.org',
    description='Mirror law, wall law and the inverse-dynamics torque controller.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'mirror_law = juggler_control.mirror_law_node:main',
            'ros2_control_bridge = juggler_control.ros2_control_bridge_node:main',
            'torque_controller = juggler_control.torque_controller_node:main',
            'wall_law = juggler_control.wall_law_node:main',
        ],
    },
)
