from glob import glob

from setuptools import find_packages, setup

package_name = "leader_node"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{package_name}"]),
        (f"share/{package_name}", ["package.xml"]),
        (f"share/{package_name}/config", glob("config/*.yaml")),
    ],
    # ROS packages (rclpy, messages) come from the ROS install or the ros-jazzy wheels.
    install_requires=[
        "setuptools",
        "numpy",
        "scipy",
        "biped_description",
        "biped_record",
        "biped_lockstep",
    ],
    zip_safe=True,
    maintainer="Biped steering maintainers",
    maintainer_email="maintainers@biped-steering.invalid",
    description="The leader of the 3D biped: intended trajectory and impedance.",
    license="BSD-3-Clause",
    entry_points={"console_scripts": ["leader = leader_node.node:main"]},
)
