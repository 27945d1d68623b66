cmake_minimum_required(VERSION 3.8)
project(kilobot_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/LightReading.msg"
  "msg/Neighbours.msg"
  "msg/MotorCommand.msg"
  "msg/SwarmReadings.msg"
  "msg/SwarmCommands.msg"
  "msg/GenerationStats.msg"
  "msg/Diagnostics.msg"
  "msg/Worker.msg"
  "msg/Lights.msg"
  "msg/Population.msg"
  "srv/SetLut.srv"
  "srv/Reset.srv"
  "srv/Evaluate.srv"
  DEPENDENCIES builtin_interfaces geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
