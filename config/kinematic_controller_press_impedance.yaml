# kinematic_controller pressing on the kr5_table with 10 N and sliding, on the effort interface (notes 001):
# the shaped impedance (M_d e'' + D e' + K e = f_m - f_ref, M_d 5 kg, K 2e4 N/m, critically damped) as the
# inner motion loop, z of base_link force-controlled by the hybrid.* PI moving its reference.
# The force is the one the table exerts on the tool (f_z = +10 N for a 10 N press downward):
#   ros2 topic pub --once wrench_reference geometry_msgs/WrenchStamped \
#     "{header: {frame_id: base_link}, wrench: {force: {z: 10.0}}}"
# robot_sim with world kr5_table gives the contact and the wrist sensor's `wrench`.
kinematic_controller:
  ros__parameters:
    robot: kuka_kr5
    end_effector_frame: tool0
    task: pose
    output_interface: effort
    force_control: impedance
    control.frame.id: base_link  # the task frame of the per-axis arrays x, y, z, rx, ry, rz
    impedance.mass: [5.0, 5.0, 5.0, 0.5, 0.5, 0.5]                        # [kg, kg m^2] M_d
    impedance.stiffness: [20000.0, 20000.0, 20000.0, 200.0, 200.0, 200.0]  # [N/m, N m/rad] K
    impedance.damping: [632.5, 632.5, 632.5, 20.0, 20.0, 20.0]            # [N s/m, N m s/rad] 2 sqrt(M K)
    impedance.force_axes: [false, false, true, false, false, false]
    hybrid.proportional_gain: [0.002, 0.002, 0.002, 0.02, 0.02, 0.02]  # [m/s per N, rad/s per N m]
    hybrid.integral_gain: [0.01, 0.01, 0.01, 0.1, 0.1, 0.1]            # [m/s per N s, rad/s per N m s]
    hybrid.max_velocity: [0.02, 0.02, 0.02, 0.2, 0.2, 0.2]           # [m/s, rad/s] the approach speed
    wrench_timeout: 0.1          # [s] of the joint_states stamps
