<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>fara_recorder</name>
  <version>0.1.0</version>
  <description>Records the suite's topics into a rosbag2 bag (MCAP storage), beside the simulation or a real robot; derives /tf and /tracking_error for viewers</description>
  <maintainer email="maintainers@fara-fxsmc.invalid">fara-fxsmc maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>fara_common</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend version_gte="3.0.0">pinocchio</exec_depend>
  <exec_depend version_gte="0.11.0">python3-rosbags-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
