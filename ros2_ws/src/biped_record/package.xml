<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>biped_record</name>
  <version>0.1.0</version>
  <description>The record of a run, without ROS: every topic of a run and its type, fixed-layout CDR codecs of the per-tick messages, the MCAP writer (rosbag2 layout, CRCs, zstd chunks, bounded loss), the checked reader, recovery of a record cut short, the summary and the per-step measures, the exit codes a run ends with.</description>
  <maintainer email="maintainers@biped-steering.invalid">Biped steering maintainers</maintainer>
  <license>BSD-3-Clause</license>
  <exec_depend>biped_description</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>python3-mcap-pip</exec_depend>
  <exec_depend>python3-zstandard-pip</exec_depend>
  <exec_depend>mcap-ros2-support</exec_depend>
  <test_depend>rclpy</test_depend>
  <test_depend>builtin_interfaces</test_depend>
  <test_depend>geometry_msgs</test_depend>
  <test_depend>nav_msgs</test_depend>
  <test_depend>rosgraph_msgs</test_depend>
  <test_depend>sensor_msgs</test_depend>
  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>
  <!-- pytest.ini runs the tests spread over the cores -->
  <test_depend>python3-pytest-xdist-pip</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
