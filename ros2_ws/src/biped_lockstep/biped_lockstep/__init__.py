"""The lock-step layer: ROS glue shared by the plant, the controller and the leader."""
