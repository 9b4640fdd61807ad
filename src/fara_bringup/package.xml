<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>fara_bringup</name>
  <version>0.1.0</version>
  <description>Bringup, recorder, offline loop, bag analysis and the fara CLI</description>
  <maintainer email="maintainers@fara-fxsmc.invalid">fara-fxsmc maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>fara_common</exec_depend>
  <exec_depend>fara_sim</exec_depend>
  <exec_depend>fara_observer</exec_depend>
  <exec_depend>fara_controller</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>pinocchio</exec_depend>
  <exec_depend version_gte="0.11.0">python3-rosbags-pip</exec_depend>
  <exec_depend version_gte="0.5.0">mcap-ros2-support</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
