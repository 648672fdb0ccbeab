# kinematic_controller inserting a peg in a hole (notes 001, hybrid force/position control: the
# peg-in-hole's natural and artificial constraints). Robot kuka_kr5_peg (a cylindrical peg on
# tool0, its end frame peg_tip), world kr5_hole. The task frame: origin at the peg's tip (the end
# effector, where the wrench is taken), axes of base_link (the hole's: z along its axis).
# Force-controlled: f_z (press the peg in: wrench_reference f_z = +10 N, the hole's push up on
# the peg when it bottoms out), mu_x and mu_y (reference 0: the peg turns about its tip until the
# walls exert no moment on it, which lines it up with the hole). Position-controlled: x, y (the
# hole's centre) and the rotation about z, from target_pose.
#   ros2 topic pub --once wrench_reference geometry_msgs/WrenchStamped \
#     "{header: {frame_id: base_link}, wrench: {force: {z: 10.0}}}"
kinematic_controller:
  ros__parameters:
    robot: kuka_kr5_peg
    end_effector_frame: peg_tip
    task: pose
    # eps of the damped pseudoinverse: the pose task's axis terms 1 - a_d^T a_e lose rank at the goal, and
    # the default 1e-3 lets the tilt drift by some 0.5 deg while the tip moves; 1e-8 holds it to 0.013 deg
    damping: 1.0e-8
    gain: 20.0                   # [1/s] fast position tracking: the force loop sits on top of it
    output_interface: velocity
    force_control: hybrid
    control.frame.id: base_link
    hybrid.selected_axes: [false, false, true, true, true, false]
    # The loops against the kr5_hole's 1e5 N/m walls, on a position-stiff robot: f_z on the bottom,
    # s^2 + k_P k s + k_I k = 0 (k_P k = 50 /s, k_I k = 600 /s^2, k_P k dt = 0.5; bottoming out at v_max
    # overshoots by about v_max / k_P = 20 N); a moment from a wall h above the tip sees k h^2 (12 N m/rad
    # at 1.1 cm, 90 at 3 cm): k_P = 0.5 keeps k_P k h^2 dt below 0.5.
    hybrid.proportional_gain: [0.0, 0.0, 0.0005, 0.5, 0.5, 0.0]  # [m/s per N, rad/s per N m]
    hybrid.integral_gain: [0.0, 0.0, 0.006, 1.0, 1.0, 0.0]       # [m/s per N s, rad/s per N m s]
    hybrid.max_velocity: [0.01, 0.01, 0.01, 0.1, 0.1, 0.1]      # [m/s, rad/s] the approach speed
    wrench_timeout: 0.1          # [s] of the joint_states stamps
