# constant_pose_publisher: Example 1's target, 0.3 m back, 0.2 m aside and 0.3 m down from
# the start pose of the end effector.
constant_pose_publisher:
  ros__parameters:
    robot: kuka_kr5
    relative_to_start: true
    position: [-0.3, 0.2, -0.3]  # [m], world axes
    orientation_rpy: [0.0, 0.0, 0.0]
    frame_id: base_link
    publish_rate: 100.0          # [Hz] in wall time; with use_sim_time one sample per /clock tick
