"""
Every run a test starts gets a ROS domain of its own.

`biped run` joins an exported ``ROS_DOMAIN_ID`` (as ROS 2 tools do), and CI exports one for
any stray process; without it here, each run the tests start reserves a free domain, and a
test that wants a given one sets it itself.
"""
import os

os.environ.pop("ROS_DOMAIN_ID", None)
