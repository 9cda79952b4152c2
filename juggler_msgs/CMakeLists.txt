cmake_minimum_required(VERSION 3.16)
project(juggler_msgs)

find_package(ament_cmake REQUIRED)
find_package(ament_cmake_python REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/BallMeasurement.msg"
  "msg/BallMeasurementArray.msg"
  "msg/BallState.msg"
  "msg/BallStateArray.msg"
  "msg/BallStateTrajectory.msg"
  "msg/JointReference.msg"
  "msg/JointReferenceTrajectory.msg"
  "msg/JointTorqueCommand.msg"
  "msg/ImpactEvent.msg"
  "srv/SpawnBall.srv"
  "srv/PerturbBall.srv"
  "srv/ResetBalls.srv"
  DEPENDENCIES builtin_interfaces std_msgs geometry_msgs
)

# Building against the ROS 2 PyPI wheels (not a full install): see cmake/pypi_wheels_fix.cmake.
# It must run after rosidl_generate_interfaces, which imports the targets it mends.
include(cmake/pypi_wheels_fix.cmake)

# ROS-side helpers shared by all nodes (topic names, QoS, conversions, diagnostics).
ament_python_install_package(juggler_interfaces)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
