<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>fara_analysis</name>
  <version>0.1.0</version>
  <description>Bag analysis without ROS: the metrics of eq 31, Table 3 and the paper's figures from recorded runs (fara analyze, fara_analyze)</description>
  <maintainer email="maintainers@fara-fxsmc.invalid">fara-fxsmc maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>fara_common</exec_depend>
  <exec_depend>fara_controller</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend version_gte="0.11.0">python3-rosbags-pip</exec_depend>
  <exec_depend version_gte="0.5.0">mcap-ros2-support</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
