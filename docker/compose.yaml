# The three nodes in three containers sharing the host's network namespace and a domain id.
# Build from the repository root: docker compose -f docker/compose.yaml up --build
x-node: &node
  build: {context: .., dockerfile: docker/Dockerfile}
  network_mode: host
  ipc: host
  environment:
    ROS_DOMAIN_ID: "42"
    ROS_AUTOMATIC_DISCOVERY_RANGE: LOCALHOST
  volumes: ["../runs:/runs"]
services:
  leader:
    <<: *node
    command: ["ros2", "run", "leader_node", "leader"]
  controller:
    <<: *node
    command: ["ros2", "run", "biped_controller", "biped_controller"]
  sim:
    <<: *node
    command: ["ros2", "run", "biped_sim", "biped_sim", "--ros-args",
              "-p", "duration:=10.0", "-p", "output:=/runs/docker", "-p",
              "start_state:=/ws/install/biped_controller/share/biped_controller/gaits/nominal.yaml"]
