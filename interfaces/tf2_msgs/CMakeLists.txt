cmake_minimum_required(VERSION 3.21)
project(tf2_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/TFMessage.msg"
  DEPENDENCIES geometry_msgs
)

# The PyPI wheels' imported rosidl_generator_py targets need local include directories.
include("${CMAKE_CURRENT_SOURCE_DIR}/../cmake/pypi_rosidl_workarounds.cmake")

ament_export_dependencies(rosidl_default_runtime)
ament_package()
