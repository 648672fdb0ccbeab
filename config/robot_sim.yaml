# robot_sim: the simulated KUKA KR5 with its four command interfaces.
#   ros2 run kinematic_control robot_sim --ros-args --params-file config/robot_sim.yaml
robot_sim:
  ros__parameters:
    robot: kuka_kr5              # or two_link_planar; robot_description_file / robot_description override it
    mode: realtime               # realtime (wall timer, zero-order hold) or lockstep (publishes /clock)
    dt: 0.01                     # [s] integration and publishing step
    command_timeout: 0.1         # [s] without a command the watchdog stops the robot (as MoveIt Servo)
    enforce_joint_limits: true   # false: the notes' ideal integrator (UAIBot's examples need it)
    substeps: 10                 # rigid-body dynamics sub-steps per dt (effort interface, drives)
    lower_level_control: false   # true: cascaded joint drives (config/drives/<robot>.yaml) track commands
    end_effector_frame: tool0    # the frame pose_command moves
    ik_position_tolerance: 0.0001     # [m]
    ik_orientation_tolerance: 0.001   # [rad]
    ik_position_only: false      # true for arms that cannot attain any orientation (planar ones)
    world: ""                    # a shipped world (kr5_table, wall) or a world file: contact; "" none
    wrench_sensor: true          # the wrist F/T sensor on `wrench`, at wrench_sensor_frame ("": tool0)
    wrench_filter_time_constant: 0.0  # [s] sensor low-pass; 0: ideal (and no noise, no bias by default)
    external_wrench_timeout: 0.0 # [s] of sim time an external_wrench is held; 0: until the next one
