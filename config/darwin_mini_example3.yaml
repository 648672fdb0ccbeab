# Example 3 of the notes: Darwin Mini's two arms carry a ball round a circle.
#   robot_sim:             robot darwin_mini_arms (its SRDF "home" is Example 3's start)
#   kinematic_controller:  this file: the stack [r_A; r_B], F = -5 r
#   circle_publisher:      the ball's path s_bd(t) = [0.35, R cos(w t), 0.6 + R sin(w t)]
kinematic_controller:
  ros__parameters:
    robot: darwin_mini_arms
    tasks: [hands_apart, ball]
    hands_apart:                 # r_A = s_E - s_D - s_ED0, s_ED0 taken at the first state
      type: relative_position
      frames: [left_hand, right_hand]
    ball:                        # r_B = (s_E + s_D) / 2 - s_bd(t)
      type: midpoint
      frames: [left_hand, right_hand]
    control_function: linear
    gain: 5.0
circle_publisher:
  ros__parameters:
    radius: 0.05
    center: [0.35, 0.0, 0.6]
    angular_speed: 2.0943951023931953   # 2 pi / 3
    plane: yz
