# lqr_controller: tau_2 = -K (x - x*) balancing acrobot_spong upright, Drake's acrobot weights.
lqr_controller:
  ros__parameters:
    robot: acrobot_spong
    equilibrium: [1.5707963267948966, 0.0]   # q* [rad]: upright (q_1 from the horizontal)
    Q: [10.0, 10.0, 1.0, 1.0]                 # weight of x = (q_1, q_2, qd_1, qd_2), diagonal
    R: [1.0]                                  # weight of u = tau_2
    torque_limit: 20.0                        # [N m]; 0: the URDF's effort limits
    swing_up: false                           # true: Spong's swing-up first, the LQR below switch_threshold
    swing_up_k_e: 5.0                         # energy gain (Drake's)
    swing_up_k_p: 50.0                        # [1/s^2] elbow PFL: qdd_2 = -k_p q_2 - k_d qd_2
    swing_up_k_d: 5.0                         # [1/s]
    switch_threshold: 1000.0                  # (x - x*)^T S (x - x*) below which the LQR balances
