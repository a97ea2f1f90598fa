<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>raps_bringup</name>
  <version>0.2.0</version>
  <description>RAPS bringup: the vehicle configurations, the orchestrator of the node graph, the in-process engine and the raps command line.</description>
  <maintainer email="raps@example.com">RAPS developers</maintainer>
  <license>Apache-2.0</license>

  <build_depend>raps_core</build_depend>
  <exec_depend>raps_core</exec_depend>
  <build_depend>raps_lockstep</build_depend>
  <exec_depend>raps_lockstep</exec_depend>
  <build_depend>raps_plant</build_depend>
  <exec_depend>raps_plant</exec_depend>
  <build_depend>raps_bms</build_depend>
  <exec_depend>raps_bms</exec_depend>
  <build_depend>raps_controller</build_depend>
  <exec_depend>raps_controller</exec_depend>
  <build_depend>raps_bag</build_depend>
  <exec_depend>raps_bag</exec_depend>
  <build_depend>raps_analysis</build_depend>
  <exec_depend>raps_analysis</exec_depend>
  <build_depend>raps_service</build_depend>
  <exec_depend>raps_service</exec_depend>
  <build_depend>raps_fleet</build_depend>
  <exec_depend>raps_fleet</exec_depend>
  <exec_depend>raps_msgs</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
