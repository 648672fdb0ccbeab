# waypoints_publisher: three KR5 end-effector poses 2 s apart, minimum-jerk in between.
waypoints_publisher:
  ros__parameters:
    times: [0.0, 2.0, 4.0]                                   # [s]
    positions: [0.0, 0.56, 0.79, 0.2, 0.6, 0.6, -0.2, 0.6, 0.5]   # [m], x y z per waypoint
    # orientations_rpy: [r1, p1, y1, ...]  [rad] per waypoint; left out: identity (use task: position)
    frame_id: base_link
    publish_rate: 100.0
