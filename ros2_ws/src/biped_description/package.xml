<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>biped_description</name>
  <version>0.1.0</version>
  <description>Parameters, URDF, Pinocchio models of both support charts, kinematics and relabelling of the leader-steered 3D biped.</description>
  <maintainer email="maintainers@biped-steering.invalid">Biped steering maintainers</maintainer>
  <license>BSD-3-Clause</license>
  <!-- The compiled chart kernels (src/chart_kernels.cpp). -->
  <build_depend>pinocchio</build_depend>
  <build_depend>eigen</build_depend>
  <build_depend>pybind11-dev</build_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>pinocchio</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>
  <!-- pytest.ini runs the tests spread over the cores -->
  <test_depend>python3-pytest-xdist-pip</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
