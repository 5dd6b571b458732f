from glob import glob
from pathlib import Path

from setuptools import Extension, find_packages, setup

package_name = "biped_description"


def chart_kernels() -> Extension:
    """
    Return the compiled 1 kHz path (src/chart_kernels.cpp) over Pinocchio's C++ API.

    It builds with gcc against the headers and libraries of the Pinocchio the Python side
    imports: the pin wheel's cmeel prefix (with the cmeel-eigen and pybind11 wheels), or a ROS
    install's prefix (with the system's Eigen and pybind11). The build takes about a minute.
    """
    import pinocchio

    prefix = Path(pinocchio.__file__).resolve().parents[4]     # <prefix>/lib/pythonX.Y/...
    include = [prefix / "include", prefix / "include" / "eigen3", Path("/usr/include/eigen3")]
    try:
        import pybind11
        include.insert(0, Path(pybind11.get_include()))
    except ImportError:                                          # pybind11-dev's headers
        pass
    return Extension(
        f"{package_name}._chart_kernels", ["src/chart_kernels.cpp"],
        include_dirs=[str(path) for path in include if path.is_dir()],
        library_dirs=[str(prefix / "lib")], runtime_library_dirs=[str(prefix / "lib")],
        libraries=["pinocchio_default"],
        define_macros=[("PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION", None),
                       ("BOOST_MPL_LIMIT_LIST_SIZE", "30"), ("BOOST_MPL_LIMIT_VECTOR_SIZE", "30"),
                       ("BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", None)],
        # No fused multiply-add: the same roundings as numpy's separate multiply and add.
        extra_compile_args=["-std=c++17", "-O2", "-ffp-contract=off", "-w"],
        language="c++")


setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    ext_modules=[chart_kernels()],
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{package_name}"]),
        (f"share/{package_name}", ["package.xml"]),
        (f"share/{package_name}/config", glob("config/*.yaml")),
        (f"share/{package_name}/urdf", glob("urdf/*.urdf")),
    ],
    # ROS packages (rclpy, messages) come from the ROS install or the ros-jazzy wheels.
    install_requires=[
        "setuptools",
        "numpy",
        "scipy",
        "pyyaml",
        "pin",
        "cmeel-eigen",
        "pybind11",
    ],
    zip_safe=False,
    maintainer="Biped steering maintainers",
    maintainer_email="maintainers@biped-steering.invalid",
    description="Parameters, URDF and Pinocchio models of the leader-steered 3D biped.",
    license="BSD-3-Clause",
    entry_points={"console_scripts": ["biped-urdf = biped_description.urdf:main"]},
)
