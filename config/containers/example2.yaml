# Example 2 of the notes in one process: the KR5 tracks a circle with its z axis along world y
# (real time, 100 Hz). Joint 4 winds past +190 deg, as in the notes: the sim's joint limits are off.
#   node_container config/containers/example2.yaml
nodes:
  - executable: robot_sim
    parameters:
      robot: kuka_kr5
      enforce_joint_limits: false
  - executable: kinematic_controller
    parameters:
      task: position_and_axis
      aligned_axis: z
  - executable: circle_publisher
    params_file: ../circle_publisher.yaml
