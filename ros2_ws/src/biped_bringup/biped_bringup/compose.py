"""
The plant, the controller and the leader as three nodes in one process.

As in a ROS 2 component container with intra-process communication: the same nodes,
parameters, topics and protocol, with one executor for the three, and the tick's messages
between them handed over within the process (``biped_lockstep.bus``) instead of through DDS;
every topic is still published on DDS for any other process. The run is the same to the last
bit; a crash of one node ends all three.

Run: python -m biped_bringup.compose --ros-args --params-file FILE (a file with a
section per node name: biped_sim, biped_controller, leader).
"""
from __future__ import annotations

import sys

from biped_controller.node import ControllerNode
from biped_sim.node import main as plant_main
from leader_node.node import LeaderNode


def main(args=None) -> int:
    return plant_main(args, peers=(ControllerNode, LeaderNode))


if __name__ == "__main__":
    sys.exit(main())
