<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>juggler_sim</name>
  <version>0.1.0</version>
  <description>MuJoCo hardware simulator of the Juggler arms: physics, balls, stereo cameras, ground truth.</description>
  <maintainer email="juggler@example.org">Juggler team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>juggler_msgs</exec_depend>
  <exec_depend>juggler_description</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <!-- rosdep keys "-pip": wheels from PyPI (requirements.txt) -->
  <exec_depend>python3-mujoco-pip</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-opencv</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-opencv</test_depend>
  <test_depend>python3-yaml</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
