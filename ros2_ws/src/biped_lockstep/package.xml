<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>biped_lockstep</name>
  <version>0.1.0</version>
  <description>The lock-step layer shared by the biped's nodes: QoS, the reply protocol as data, a base for the replying nodes, the time owner's exchange, run keys, pacing, the scene broadcast and the live view. ROS glue only, no physics; the topics, codecs and the record are biped_record's.</description>
  <maintainer email="maintainers@biped-steering.invalid">Biped steering maintainers</maintainer>
  <license>BSD-3-Clause</license>
  <exec_depend>biped_description</exec_depend>
  <exec_depend>biped_record</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>python3-foxglove-sdk-pip</exec_depend>
  <exec_depend>python3-websockets</exec_depend>
  <test_depend>builtin_interfaces</test_depend>
  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>
  <!-- pytest.ini runs the tests spread over the cores -->
  <test_depend>python3-pytest-xdist-pip</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
