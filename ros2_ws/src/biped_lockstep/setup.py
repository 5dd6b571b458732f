from setuptools import find_packages, setup

package_name = "biped_lockstep"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={package_name: ["loopback_fastdds.xml"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{package_name}"]),
        (f"share/{package_name}", ["package.xml"]),
    ],
    # ROS packages (rclpy, messages) come from the ROS install or the ros-jazzy wheels.
    install_requires=[
        "setuptools",
        "numpy",
        "rosbags",
        "foxglove-sdk",
        "websockets",
        "biped_description",
        "biped_record",
    ],
    zip_safe=True,
    maintainer="Biped steering maintainers",
    maintainer_email="maintainers@biped-steering.invalid",
    description="The lock-step layer of the biped's nodes: QoS, the "
                "reply protocol, a node base, the scene and the live view.",
    license="BSD-3-Clause",
)
