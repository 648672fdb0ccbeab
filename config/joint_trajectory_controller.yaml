# joint_trajectory_controller: the FollowJointTrajectory server MoveIt drives (controller
# joint_trajectory_controller, action_ns follow_joint_trajectory) in front of robot_sim, with
# ros2_controllers' parameter names. The KR5 on the velocity interface.
joint_trajectory_controller:
  ros__parameters:
    robot: kuka_kr5
    joints: [joint_a1, joint_a2, joint_a3, joint_a4, joint_a5, joint_a6]
    command_interfaces: [velocity]
    allow_partial_joints_goal: false
    interpolation_method: splines
    action_monitor_rate: 20.0     # feedback [Hz]
    stop_duration: 0.2            # a cancel stops the robot within this [s]
    constraints:
      stopped_velocity_tolerance: 0.01   # [rad/s] at the end
      goal_time: 0.5                     # [s] after the end to meet the goal tolerances
      joint_a1: {trajectory: 0.05, goal: 0.002}   # [rad]
      joint_a2: {trajectory: 0.05, goal: 0.002}
      joint_a3: {trajectory: 0.05, goal: 0.002}
      joint_a4: {trajectory: 0.05, goal: 0.002}
      joint_a5: {trajectory: 0.05, goal: 0.002}
      joint_a6: {trajectory: 0.05, goal: 0.002}
    gains:                        # velocity interface: u = dq_d/dt + p (q_d - q), p [1/s]
      joint_a1: {p: 10.0}
      joint_a2: {p: 10.0}
      joint_a3: {p: 10.0}
      joint_a4: {p: 10.0}
      joint_a5: {p: 10.0}
      joint_a6: {p: 10.0}
