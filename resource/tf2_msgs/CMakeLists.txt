# tf2_msgs' message (TFMessage) only, for environments without ROS 2 installed: arms_cell's
# `make setup` builds it with the PyPI rosidl wheels (resource/rosidl_build) when
# `import tf2_msgs.msg` fails. On a ROS 2 install, its own tf2_msgs is used; a colcon workspace
# holding arms_cell does not build this one (colcon, like rosdep, does not look for packages
# inside a package's directory).
cmake_minimum_required(VERSION 3.14)
project(tf2_msgs)

find_package(ament_cmake REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(rosidl_default_generators REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/TFMessage.msg"
  DEPENDENCIES geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
