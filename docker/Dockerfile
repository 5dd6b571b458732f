# The same nodes on the system's ROS 2 Jazzy, built with colcon. Not tested here (no Docker
# engine on the development machines); see README.
FROM ros:jazzy
RUN apt-get update && apt-get install -y --no-install-recommends \
      python3-pip python3-numpy python3-scipy python3-yaml python3-matplotlib \
      ros-jazzy-pinocchio \
    && rm -rf /var/lib/apt/lists/*
# Not in Debian/ROS apt for Jazzy: the MCAP libraries.
RUN pip3 install --break-system-packages mcap==1.6.0 mcap-ros2-support==0.6.0 rosbags==0.11.9
WORKDIR /ws
COPY ros2_ws/src src
RUN . /opt/ros/jazzy/setup.sh && colcon build --symlink-install
ENV ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
COPY docker/entrypoint.sh /entrypoint.sh
ENTRYPOINT ["/entrypoint.sh"]
CMD ["ros2", "run", "biped_sim", "biped_sim", "--ros-args", "-p", \
     "start_state:=/ws/install/biped_controller/share/biped_controller/gaits/nominal.yaml"]
