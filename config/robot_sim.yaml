# robot_sim: the simulated KUKA KR5 on its velocity interface.
#   ros2 run kinematic_control robot_sim --ros-args --params-file config/robot_sim.yaml
robot_sim:
  ros__parameters:
    robot: kuka_kr5              # or two_link_planar; robot_description_file / robot_description override it
    mode: realtime               # realtime (wall timer, zero-order hold) or lockstep (publishes /clock)
    dt: 0.01                     # [s] integration and publishing step
    command_timeout: 0.1         # [s] without a command the robot stops (as MoveIt Servo)
    enforce_joint_limits: true   # false: the notes' ideal integrator (UAIBot's examples need it)
