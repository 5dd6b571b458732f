from glob import glob

from setuptools import find_packages, setup

package_name = "biped_bringup"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{package_name}"]),
        (f"share/{package_name}", ["package.xml"]),
        (f"share/{package_name}/config/scenarios", glob("config/scenarios/*.yaml")),
        (f"share/{package_name}/config/foxglove", glob("config/foxglove/*.json")),
        (f"share/{package_name}/config/sweeps", glob("config/sweeps/*.yaml")),
    ],
    # ROS packages (rclpy, messages) come from the ROS install or the ros-jazzy wheels.
    install_requires=[
        "setuptools",
        "numpy",
        "matplotlib",
        "pillow",
        "pyyaml",
        "dask",
        "distributed",
        "pyarrow",
        "biped_description",
        "biped_record",
        "biped_lockstep",
        "biped_sim",
        "biped_controller",
        "biped_gait",
        "leader_node",
    ],
    zip_safe=True,
    maintainer="Biped steering maintainers",
    maintainer_email="maintainers@biped-steering.invalid",
    description="The biped command-line tool.",
    license="BSD-3-Clause",
    entry_points={"console_scripts": ["biped = biped_bringup.cli:main"]},
)
