# lemniscate_publisher: a figure eight in front of the KR5, z axis along world y (run the
# controller with task: position_and_axis, as for Example 2's circle).
lemniscate_publisher:
  ros__parameters:
    size: 0.2                    # [m] half the width of the figure
    center: [0.0, 0.6, 0.6]      # [m] where it crosses itself
    angular_speed: 0.7853981633974483  # [rad/s] a figure every 8 s
    plane: xz
    phase: 0.0
    fixed_axis: [0.0, 1.0, 0.0]
    frame_id: base_link
    publish_rate: 100.0
