<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>fara_controller</name>
  <version>0.1.0</version>
  <description>Proposed fixed-time law (eq 13, 17), SMC (eq 29), NFTSMC (eq 30) and a computed-torque PD baseline, the controller nodes, and fara_control: the observer and a controller in one process</description>
  <maintainer email="maintainers@fara-fxsmc.invalid">fara-fxsmc maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>fara_common</exec_depend>
  <exec_depend>fara_observer</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-numba</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
