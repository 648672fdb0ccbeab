# Cascaded drive gains of darwin_mini_arms (robot_sim/drives.py, notes 001): per joint, in the
# URDF's joint order [left_joint_1 .. left_joint_3, right_joint_1 .. right_joint_3] (q = [q_E; q_D]).
# Read by DriveGains.for_robot / DriveGains.from_yaml.
#   outer P loop:  qd_ref = qd_ff + K_p (q_ref - q)
#   inner PI loop: tau = K_v (e_v + (1/T_i) integral e_v dt) + G(q),  e_v = qd_ref - qd
# Chosen as default_gains(robot, bandwidth=50) does, K_v = m_ii omega_v with omega_v = 50 rad/s,
# T_i = 4 / omega_v, K_p = omega_v / 5, from m_ii = diag M(q_home), q_home = Example 3's start
# (the SRDF's "home"), of the URDF's ESTIMATED inertias (uaibot has none; no rotor inertia):
#   m_ii = 0.0909, 0.0637, 0.0107 kg m^2 per arm.
# The fastest velocity loop, eig(M^-1 K_v), is 430 rad/s at home and along all of Example 3, so a
# 1 ms drive sample (dt = 0.01 s in 10 sub-steps) is fast enough there; with an elbow folded it
# reaches about 2500 rad/s, which needs a shorter sample. Re-derive these whenever the URDF's
# inertias change (print(default_gains(RobotModel.shipped("darwin_mini_arms")))).
# torque_limit: the URDF's effort limits (10 N m) when left out.
position_gain: [10.0, 10.0, 10.0, 10.0, 10.0, 10.0]      # K_p [1/s]
velocity_gain: [4.547, 3.187, 0.5357, 4.547, 3.187, 0.5357]  # K_v [N m s/rad]
integral_time: [0.08, 0.08, 0.08, 0.08, 0.08, 0.08]      # T_i [s]
gravity_feedforward: true                                # tau += G(q): the notes' torque feedforward
