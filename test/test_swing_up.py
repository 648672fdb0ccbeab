"""Spong's swing-up: the partial feedback linearization does make qdd_2 = y, and the acrobot of
Spong 1994 / Drake swings up from hanging down and stays balanced upright."""

from __future__ import annotations

import numpy as np
import pytest

from control_core.control.lqr import LqrRegulator
from control_core.control.swing_up import BALANCE, SpongSwingUp
from control_core.model.dynamics import RigidBodyDynamics
from control_core.model.robot_model import RobotModel
from control_core.simulation.simulator import SimulatedRobot

UPRIGHT = np.array([np.pi / 2, 0.0])
#: Drake's run_swing_up start, in this package's convention: theta_1 0.1 rad off hanging straight
#: down, theta_2 = -0.1 rad, theta_2' = 0.02 rad/s (at rest exactly down the law gives u = 0).
START_Q, START_QD = np.array([-np.pi / 2 + 0.1, -0.1]), np.array([0.0, 0.02])


#: The point-mass acrobot's swing-up gains. With Drake's (k_e 5, k_p 50, k_d 5) its energy stalls
#: 0.4-0.75 J above E*: the stiff elbow loop straightens the elbow (|q_2| < 1e-12), so u_e =
#: -k_e (E - E*) qd_2 vanishes and the arm turns over the top for ever, never within the LQR's
#: basin (at upright, a start of 0.1 rad/s on the shoulder alone already falls, for any Q tried
#: and 20 or 100 N m). A softer elbow (k_p 10, k_d 1) keeps it moving while k_e 20 pumps.
POINT_MASS_GAINS = {"k_e": 20.0, "k_p": 10.0, "k_d": 1.0}


def swing_up_for(name: str, substeps: int = 1, **gains: float) -> SpongSwingUp:
    dynamics = RigidBodyDynamics(RobotModel.shipped(name), substeps=substeps)
    balance = LqrRegulator(dynamics, UPRIGHT, [10.0, 10.0, 1.0, 1.0], 1.0, torque_limit=20.0)
    return SpongSwingUp(dynamics, balance, **gains)


def test_partial_feedback_linearization_makes_the_elbow_follow_y_and_the_energy_target_is_upright():
    controller = swing_up_for("acrobot_spong")
    dynamics = controller.dynamics
    # E* = U(upright) = (m1 lc1 + m2 (l1 + lc2)) g, Drake's E_desired
    assert controller.target_energy == pytest.approx((1.0 * 0.5 + 1.0 * (1.0 + 1.0)) * 9.81, rel=1e-12)
    unpumped = SpongSwingUp(dynamics, controller.balance, k_e=0.0)
    rng = np.random.default_rng(5)
    for _ in range(50):
        q, qd = rng.uniform(-np.pi, np.pi, 2), rng.uniform(-3.0, 3.0, 2)
        u = unpumped.swing_up_input(q, qd)
        qdd = dynamics.acceleration(q, qd, np.array([0.0, u]))
        wrapped = (q[1] + np.pi) % (2 * np.pi) - np.pi
        np.testing.assert_allclose(qdd[1], -50.0 * wrapped - 5.0 * qd[1], rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize(("name", "gains"), [("acrobot_spong", {}), ("acrobot", POINT_MASS_GAINS)])
def test_the_acrobots_swing_up_from_hanging_down_and_stay_balanced_for_10_s(name, gains):
    controller = swing_up_for(name, **gains)
    dynamics = controller.dynamics
    sim = SimulatedRobot(dynamics.robot, 0.001, initial_positions=START_Q, dynamics=dynamics)
    sim.velocity = START_QD.copy()
    reached, held_from, largest_torque = None, None, 0.0
    for _ in range(40000):  # 40 s at most
        tau = controller.torque(sim.q, sim.velocity)
        assert tau[0] == 0.0
        largest_torque = max(largest_torque, abs(tau[1]))
        sim.set_effort_command(tau)
        sim.step()
        inside = np.linalg.norm(controller.balance.state_error(sim.q, sim.velocity)) < 1e-3
        reached = reached or (sim.time if inside else None)
        held_from = (held_from or sim.time) if inside else None
        if held_from is not None and sim.time - held_from >= 10.0:
            break
    assert held_from is not None and sim.time - held_from >= 10.0, f"|x - x*| at {sim.time} s is not below 1e-3"
    assert controller.mode == BALANCE and sim.passive_torque_commands == 0 and largest_torque <= 20.0
    # measured (dt = 1 ms, one sub-step): acrobot_spong within 1e-3 from 18.612 s, the point-mass
    # acrobot (POINT_MASS_GAINS) from 12.815 s; each held 10 s. The point-mass one is caught from
    # this start, not from every start: of four others, from 24.3 and 37.4 s, and two not in 40 s
    # (the cost-to-go switch hands over and back hundreds of times: its S has condition 5.7e5).
    print(f"{name}: |x - x*| < 1e-3 from {held_from:.3f} s (first at {reached:.3f} s), held 10 s")
