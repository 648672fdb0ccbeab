# Example 1 of the notes in one process: the KR5 reaches the pose 0.3 m back, 0.2 m aside and
# 0.3 m down from its start pose, with the saturated F (real time, 100 Hz).
#   node_container config/containers/example1.yaml
# The same as the three processes
#   robot_sim --ros-args --params-file config/robot_sim.yaml
#   kinematic_controller --ros-args --params-file config/kinematic_controller.yaml -p control_function:=saturated
#   constant_pose_publisher --ros-args --params-file config/constant_pose_publisher.yaml
nodes:
  - executable: robot_sim
    params_file: ../robot_sim.yaml
  - executable: kinematic_controller
    params_file: ../kinematic_controller.yaml
    parameters:
      control_function: saturated
  - executable: constant_pose_publisher
    params_file: ../constant_pose_publisher.yaml
