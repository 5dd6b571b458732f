from glob import glob

from setuptools import find_packages, setup

package_name = "biped_gait"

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
        "cyipopt-wheels",
        "pin",
        "biped_description",
        "biped_record",
        "biped_sim",
        "biped_controller",
    ],
    zip_safe=True,
    maintainer="Biped steering maintainers",
    maintainer_email="maintainers@biped-steering.invalid",
    description="Offline tools for the leader-steered 3D biped: closed loop, Poincare maps, "
                "gaits.",
    license="BSD-3-Clause",
)
