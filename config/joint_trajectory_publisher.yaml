# joint_trajectory_publisher: the KR5 from home to two joint configurations, 2 s apart, minimum-jerk;
# run the controller with task: joint.
joint_trajectory_publisher:
  ros__parameters:
    robot: kuka_kr5
    times: [0.0, 2.0, 4.0]           # [s]
    positions: [1.57, -1.57, 0.0, 0.0, 0.0, 0.0,
                1.2, -1.2, 0.3, 0.5, -0.5, 0.5,
                0.8, -1.4, 0.2, -0.3, 0.6, -0.2]   # [rad], 6 per waypoint
    publish_rate: 100.0
