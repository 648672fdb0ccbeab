# circle_publisher: Example 2's circle, s_d(t) = [R cos(w t), y_c, z_c + R sin(w t)], with the
# reference's z axis along world y (run the controller with task: position_and_axis).
circle_publisher:
  ros__parameters:
    radius: 0.2                  # [m]
    center: [0.0, 0.6, 0.6]      # [m]
    angular_speed: 1.5707963267948966  # [rad/s]
    plane: xz
    phase: 0.0
    fixed_axis: [0.0, 1.0, 0.0]
    frame_id: base_link
    publish_rate: 100.0
