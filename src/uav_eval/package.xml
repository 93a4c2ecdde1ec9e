<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>uav_eval</name>
  <version>0.1.0</version>
  <description>Monte Carlo evaluation of the guidance stack (batch encounters, peers side by side).</description>
  <maintainer email="uav-guidance@example.com">UAV guidance maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>uav_common</exec_depend>
  <exec_depend>ph_planner</exec_depend>
  <exec_depend>vo_avoider</exec_depend>
  <exec_depend>backstep_tracker</exec_depend>
  <exec_depend>uav_sim</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
