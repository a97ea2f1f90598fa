<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>raps_fleet</name>
  <version>0.1.0</version>
  <description>RAPS fleet interface: tasks (drive to a chainage, work, charge) with energy forecast and refusal, chargers, the raps_msgs/action/Task server, and a VDA 5050 v2.1 bridge over MQTT.</description>
  <maintainer email="raps@example.com">RAPS developers</maintainer>
  <license>Apache-2.0</license>

  <build_depend>raps_core</build_depend>
  <exec_depend>raps_core</exec_depend>
  <exec_depend>raps_plant</exec_depend>
  <exec_depend>raps_bms</exec_depend>
  <exec_depend>raps_controller</exec_depend>
  <exec_depend>raps_service</exec_depend>
  <exec_depend>raps_lockstep</exec_depend>
  <exec_depend>raps_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>action_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-paho-mqtt</exec_depend>
  <exec_depend>python3-jsonschema</exec_depend>
  <exec_depend>ament_index_python</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-jsonschema</test_depend>
  <test_depend>mosquitto</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
