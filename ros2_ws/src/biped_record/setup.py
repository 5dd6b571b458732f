from setuptools import find_packages, setup

package_name = "biped_record"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{package_name}"]),
        (f"share/{package_name}", ["package.xml"]),
    ],
    install_requires=[
        "setuptools",
        "numpy",
        "rosbags",
        "mcap",
        "zstandard",
        "mcap-ros2-support",
        "biped_description",
    ],
    zip_safe=True,
    maintainer="Biped steering maintainers",
    maintainer_email="maintainers@biped-steering.invalid",
    description="The record of a run, without ROS: topics and message codecs, the MCAP "
                "writer and the checked reader, recovery, the summary and the per-step "
                "measures.",
    license="BSD-3-Clause",
)
