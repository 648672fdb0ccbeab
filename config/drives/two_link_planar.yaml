# Cascaded drive gains of two_link_planar (robot_sim/drives.py, notes 001): per joint, in the
# URDF's joint order [joint_1, joint_2]. Read by DriveGains.for_robot / DriveGains.from_yaml.
#   outer P loop:  qd_ref = qd_ff + K_p (q_ref - q)
#   inner PI loop: tau = K_v (e_v + (1/T_i) integral e_v dt) + G(q),  e_v = qd_ref - qd
# Chosen as default_gains(robot, bandwidth=50) does: m_ii = diag M(q_home), q_home = [0, 0.5]:
#   m_11 = 3 + 2 cos 0.5 = 4.755 kg m^2, m_22 = 1 kg m^2 (1 kg point masses, l = 1 m);
#   K_v = m_ii omega_v with omega_v = 50 rad/s (velocity-step rise time about 30 ms);
#   T_i = 4 / omega_v = 0.08 s (the PI loop critically damped: (s + omega_v/2)^2);
#   K_p = omega_v / 5 = 10 1/s, well below the velocity loop.
# Coupling spreads the velocity loops' rates, eig(M^-1 K_v): 27 and 360 rad/s at home, so the
# drive must sample at about 1 kHz (the simulator's sub-steps). A gain left out is derived at
# run time by default_gains. torque_limit: the URDF's effort limits (100 N m) when left out.
position_gain: [10.0, 10.0]        # K_p [1/s]
velocity_gain: [237.8, 50.0]       # K_v [N m s/rad]
integral_time: [0.08, 0.08]        # T_i [s]
gravity_feedforward: true          # tau += G(q): the notes' torque feedforward
