<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>control_msgs</name>
  <version>5.10.0</version>
  <description>
    The part of ROS 2 Jazzy's control_msgs (5.x) this package uses, for machines without ROS 2
    (the PyPI wheels have no control_msgs): action/FollowJointTrajectory,
    msg/JointTrajectoryControllerState, msg/JointJog and the msg/JointTolerance and
    msg/JointComponentTolerance the action uses. Same definitions, so the same type hashes, as
    the Jazzy release. Built by interfaces/build_interfaces.sh, which skips it wherever a
    control_msgs is already importable.
  </description>
  <maintainer email="kinematic-control@example.com">kinematic_control developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>action_msgs</depend>
  <depend>builtin_interfaces</depend>
  <depend>geometry_msgs</depend>
  <depend>std_msgs</depend>
  <depend>trajectory_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
