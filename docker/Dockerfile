# The same nodes on the system's ROS 2 Jazzy, built with colcon. Not built here (no Docker
# engine on the development machines); tests/test_docker.py checks this file against
# requirements.lock and the packages' runtime dependencies; see docs/deployment.md.
FROM ros:jazzy
# From the distribution, as rosdep resolves the package.xml keys: what ROS's own binaries are
# built against (its message packages against this numpy), Pinocchio, tf2_msgs, and the
# headers the chart kernels compile with.
RUN apt-get update && apt-get install -y --no-install-recommends \
      python3-pip python3-setuptools python3-numpy python3-scipy python3-yaml \
      python3-matplotlib python3-pil ros-jazzy-pinocchio ros-jazzy-tf2-msgs \
      libeigen3-dev pybind11-dev \
    && rm -rf /var/lib/apt/lists/*
# Every other runtime dependency, and all they need, at the versions requirements.lock pins
# (the set CI tests), without resolution: pip would otherwise pull a numpy of its own.
RUN pip3 install --no-cache-dir --break-system-packages --no-deps \
      apsw==3.54.1.0 backports-zstd==1.8.1 click==8.5.1 cloudpickle==3.1.3 \
      cyipopt-wheels==1.7.0.dev0 dask==2026.8.0 \
      distributed==2026.8.0 foxglove-sdk==0.30.3 fsspec==2026.9.0 jinja2==3.1.6 \
      locket==1.0.0 lz4==4.4.5 markupsafe==3.0.4 mcap==1.6.0 mcap-ros2-support==0.6.0 \
      msgpack==1.2.4 packaging==26.4 partd==1.4.2 psutil==7.2.2 pyarrow==26.0.1 \
      rosbags==0.11.9 ruamel-yaml==0.19.1 sortedcontainers==2.4.0 tblib==3.2.2 toolz==1.2.0 \
      tornado==6.6.2 websockets==17.4 zict==3.0.0 zstandard==0.26.0
WORKDIR /ws
COPY ros2_ws/src src
RUN . /opt/ros/jazzy/setup.sh && colcon build --symlink-install
ENV ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
COPY docker/entrypoint.sh /entrypoint.sh
ENTRYPOINT ["/entrypoint.sh"]
CMD ["ros2", "run", "biped_sim", "biped_sim", "--ros-args", "-p", \
     "start_state:=/ws/install/biped_controller/share/biped_controller/gaits/nominal.yaml"]
