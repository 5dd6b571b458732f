<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>biped_gait</name>
  <version>0.1.0</version>
  <description>Offline tools for the 3D biped: in-process closed loop, Poincare maps, gaits, forced hybrid zero dynamics.</description>
  <maintainer email="maintainers@biped-steering.invalid">Biped steering maintainers</maintainer>
  <license>BSD-3-Clause</license>
  <exec_depend>biped_description</exec_depend>
  <exec_depend>biped_record</exec_depend>
  <exec_depend>biped_sim</exec_depend>
  <exec_depend>biped_controller</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-cyipopt-wheels-pip</exec_depend>
  <exec_depend>pinocchio</exec_depend>
  <test_depend>leader_node</test_depend>
  <test_depend>python3-yaml</test_depend>
  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>
  <!-- pytest.ini runs the tests spread over the cores -->
  <test_depend>python3-pytest-xdist-pip</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
