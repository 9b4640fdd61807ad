<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>fara_bringup</name>
  <version>0.1.0</version>
  <description>Bringup: the fara command line (fara run, offline, compare, study), the launch file and the configuration of a run</description>
  <maintainer email="maintainers@fara-fxsmc.invalid">fara-fxsmc maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>fara_common</exec_depend>
  <exec_depend>fara_sim</exec_depend>
  <exec_depend>fara_observer</exec_depend>
  <exec_depend>fara_controller</exec_depend>
  <exec_depend>fara_recorder</exec_depend>
  <exec_depend>fara_analysis</exec_depend>
  <exec_depend>fara_studies</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend version_gte="0.11.0">python3-rosbags-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
