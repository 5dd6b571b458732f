from glob import glob

from setuptools import find_packages, setup

package_name = "biped_controller"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{package_name}"]),
        (f"share/{package_name}", ["package.xml"]),
        (f"share/{package_name}/config", glob("config/*.yaml")),
        (f"share/{package_name}/gaits", glob("gaits/*.yaml")),
    ],
    # ROS packages (rclpy, messages) come from the ROS install or the ros-jazzy wheels.
    install_requires=[
        "setuptools",
        "numpy",
        "pin",
        "pyyaml",
        "biped_description",
        "biped_record",
        "biped_lockstep",
    ],
    zip_safe=True,
    maintainer="Biped steering maintainers",
    maintainer_email="maintainers@biped-steering.invalid",
    description="HZD and arm impedance controller of the leader-steered 3D biped.",
    license="BSD-3-Clause",
    entry_points={"console_scripts": ["biped_controller = biped_controller.node:main"]},
)
