from glob import glob

from setuptools import find_packages, setup

package_name = "biped_sim"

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
        "pin",
        "pyyaml",
        "biped_description",
        "biped_record",
        "biped_lockstep",
    ],
    zip_safe=True,
    maintainer="Biped steering maintainers",
    maintainer_email="maintainers@biped-steering.invalid",
    description="Hybrid plant of the leader-steered 3D biped.",
    license="BSD-3-Clause",
    entry_points={"console_scripts": ["biped_sim = biped_sim.node:main"]},
)
