# rosdep keys the workspace's package.xml files use that ros/rosdistro does not define
# (checked against rosdistro's rosdep/base.yaml, rosdep/python.yaml and jazzy/distribution.yaml):
# Python libraries that rosdistro has no key for, named the way it names such keys (-pip).
# Every other key resolves from rosdistro itself. To use these (docs/deployment.md, "Installing
# it the ROS way"):
#   echo "yaml file://$PWD/ros2_ws/rosdep.yaml" | \
#     sudo tee /etc/ros/rosdep/sources.list.d/50-biped.list
#   rosdep update && rosdep install --from-paths ros2_ws/src --ignore-src -y
# requirements.lock pins the versions CI tests; tests/test_packaging.py checks that every key
# resolves from rosdistro or from here, and that each PyPI name here is pinned there.
python3-cyipopt-wheels-pip:
  '*':
    pip:
      packages: [cyipopt-wheels]
python3-distributed-pip:
  '*':
    pip:
      packages: [distributed]
python3-foxglove-sdk-pip:
  '*':
    pip:
      packages: [foxglove-sdk]
python3-mcap-pip:
  '*':
    pip:
      packages: [mcap]
python3-pyarrow-pip:
  '*':
    pip:
      packages: [pyarrow]
python3-pytest-xdist-pip:
  '*':
    pip:
      packages: [pytest-xdist]
python3-zstandard-pip:
  '*':
    pip:
      packages: [zstandard]
