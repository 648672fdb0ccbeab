# Example 3 of the notes in one process: Darwin Mini's two arms carry a ball round a circle
# (the stack [r_A; r_B] of the relative task and the midpoint task; real time, 100 Hz).
#   node_container config/containers/example3.yaml
nodes:
  - executable: robot_sim
    parameters:
      robot: darwin_mini_arms
  - executable: kinematic_controller
    params_file: ../darwin_mini_example3.yaml
  - executable: circle_publisher
    params_file: ../darwin_mini_example3.yaml
