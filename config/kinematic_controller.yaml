# kinematic_controller: u = J_r^+(eps) (F(r) - dr/dt), Example 1's settings.
kinematic_controller:
  ros__parameters:
    robot: kuka_kr5
    end_effector_frame: tool0
    task: pose                   # pose | position | position_and_axis
    aligned_axis: z              # for position_and_axis
    control_function: linear     # linear: F = -gain r;  saturated: A = saturation, w_tol = tolerance
    gain: 2.0                    # [1/s]
    saturation: 0.25
    tolerance: 0.01
    damping: 0.001               # eps of the damped pseudoinverse
    output_interface: velocity   # velocity | position (q_0 + integral of u) | effort (computed torque)
    command_period: 0.01         # [s] dt of the position and effort outputs: the robot's cycle
    limit_velocity: true         # scale u down to the URDF velocity limits, keeping its direction
    effort_kp: 400.0             # [1/s^2] computed torque
    effort_kd: 40.0              # [1/s]
    convergence_tolerance: 0.001
