from glob import glob

from setuptools import find_packages, setup

package_name = 'juggler_sim'

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
    ],
    package_data={package_name: ["models/*.xml", "scenarios/*.yaml"]},
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="Juggler team",
    maintainer_email="juggler@example.org",
    description="MuJoCo hardware simulator of the Juggler arms: physics, balls, stereo cameras, "
        "ground truth.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "sim = juggler_sim.sim_node:main",
            "stereo_camera = juggler_sim.stereo_camera_node:main",
            "drawn_camera = juggler_sim.drawn_camera_node:main",
            "rigid_body_driver = juggler_sim.rigid_body_driver_node:main",
        ],
    },
)
