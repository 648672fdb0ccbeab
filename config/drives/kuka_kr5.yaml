# Cascaded drive gains of kuka_kr5 (robot_sim/drives.py, notes 001): per joint, in the URDF's
# joint order [joint_a1 .. joint_a6]. Read by DriveGains.for_robot / DriveGains.from_yaml.
#   outer P loop:  qd_ref = qd_ff + K_p (q_ref - q)
#   inner PI loop: tau = K_v (e_v + (1/T_i) integral e_v dt) + G(q),  e_v = qd_ref - qd
# Chosen as default_gains(robot, bandwidth=50) does, K_v = m_ii omega_v with omega_v = 50 rad/s,
# T_i = 4 / omega_v, K_p = omega_v / 5, from m_ii = diag M(q_home), q_home = UAIBot's
# [1.570, -1.570, 0, 0, 0, 0], of the URDF's first estimated inertias: links (solids of one
# density summing to 29 kg) plus the reflected rotor inertia J_m N^2 of the drake:rotor_inertia /
# drake:gear_ratio tags (0.26, 0.40, 0.26, 0.053, 0.053, 0.020 kg m^2), which dominates the wrist:
#   m_ii = 1.00, 2.55, 0.72, 0.059, 0.055, 0.020 kg m^2.
# These are estimates, not identified on a robot: re-derive them whenever the URDF's inertias
# change (print(default_gains(RobotModel.shipped("kuka_kr5")))), or delete velocity_gain to have
# it derived at run time. They assume the simulated dynamics carry the rotor inertia
# (pinocchio model.armature): without it the wrist's velocity loops become about 100 times
# faster and CascadedDrives refuses a 1 ms sample period. torque_limit: the URDF's effort limits.
position_gain: [10.0, 10.0, 10.0, 10.0, 10.0, 10.0]     # K_p [1/s]
velocity_gain: [50.0, 128.0, 36.0, 3.0, 2.7, 1.0]       # K_v [N m s/rad]
integral_time: [0.08, 0.08, 0.08, 0.08, 0.08, 0.08]     # T_i [s]
gravity_feedforward: true                               # tau += G(q): the notes' torque feedforward
