<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>kinematic_control</name>
  <version>0.1.0</version>
  <description>
    Task-space kinematic control of robot arms (task functions, damped pseudoinverse, scalar
    control functions) around a simulated robot that offers the command interfaces of a real
    one, with reference publishers, all as rclpy nodes over a pure numpy/pinocchio core.
  </description>
  <maintainer email="kinematic-control@example.com">kinematic_control developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>control_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <!-- robot_sim's /tf and /tf_static -->
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>pinocchio</exec_depend>
  <!-- the damped pseudoinverse's LLT: pinocchio's bindings, imported directly -->
  <exec_depend>eigenpy</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <!-- the drives' gain files, config/drives/*.yaml -->
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <!-- live_view, bag_view: meshcat from PyPI (pip install meshcat==0.3.2), with the tornado and
       umsgpack (u-msgpack-python) its server imports; no rosdep key -->
  <!-- control_core/planning: OMPL's Python bindings from PyPI (pip install ompl==2.0.1); the
       ros-jazzy-ompl package has no Python bindings; toppra from PyPI (pip install toppra==0.6.10), no rosdep key -->

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
