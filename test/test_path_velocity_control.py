"""Path velocity control (notes 001, Dahl) against plain tracking of the nominal timing, on the
two-link arm's effort interface, when the nominal timing becomes infeasible: the drives give
only half the torque the time-optimal parametrization was computed for, or a load disturbance
pushes on joint 1.

The path error is the distance of q(t) from the geometric path, min_s |q(t) - f(s)| [rad]
(f sampled at 20,001 points, a k-d tree finds the nearest). The plant is the rigid-body model
(`run_drive_limited_loop`: RigidBodyDynamics.step, ABA, semi-implicit Euler, 10 sub-steps per
1 ms cycle) with the torque clamped to what the drives give. `path_tracking_plot` draws it.

Measured (the path of path_tracking_plot around the disc, nominal T = 0.492 s; 1 ms cycles,
K_p 400, K_d 40; load average ~10):
- half torque: largest path error plain 0.651 rad (not at the goal within 1e-3 rad by the end
  of the run), PVC 0.00023 rad; PVC at the goal after 1.305 s, sigma'' limited in 112 cycles.
- load of -30 N m on joint 1 for 0.3 s: plain 0.062 rad, PVC 0.028 rad, at the goal after
  0.976 s. The load is not in the model, so PVC only slows down once the feedback has seen the
  error: it halves the deviation, it does not remove it.
"""

from __future__ import annotations

import numpy as np
import pytest

from control_core.control.joint_control import ComputedTorqueControl
from control_core.control.path_velocity_control import PathVelocityControl, SplineTiming, path_error
from control_core.joint_loop import run_drive_limited_loop
from control_core.model.dynamics import RigidBodyDynamics
from control_core.model.robot_model import RobotModel
from control_core.references.joint_reference import JointReference
from control_core.references.joint_splines import JointSpline, SplineDegree
from control_core.references.time_optimal import TimeOptimalParametrization
from graph_tools.plots.path_tracking_plot import DT, KD, KP, WAYPOINTS

GOAL_TOLERANCE = 1e-3


@pytest.fixture(scope="module")
def nominal():
    robot = RobotModel.shipped("two_link_planar")
    trajectory = TimeOptimalParametrization(robot).parametrize(WAYPOINTS)
    return robot, RigidBodyDynamics(robot), trajectory


def arrival(positions: np.ndarray) -> float:
    """The time [s] from which q stays within the tolerance of the goal (inf: never)."""
    away = np.flatnonzero(np.abs(positions - WAYPOINTS[-1]).max(axis=1) >= GOAL_TOLERANCE)
    if away.size and away[-1] == len(positions) - 1:
        return float("inf")
    return (away[-1] + 1 if away.size else 0) * DT


#: scenario: (the drives' torque as a fraction of the URDF's, the disturbance d(t) [N m], the
#: largest path error PVC may have [rad], by how much plain tracking's must exceed it).
SCENARIOS = {
    # drives at half the limit the timing assumed
    "half torque": (0.5, lambda t: np.zeros(2), 0.01, 5.0),
    # full drives, an unmodelled load of -30 N m on joint 1 for 0.3 s from t = 0.2 s: only the
    # feedback sees it, so PVC slows down only once the error has grown
    "load disturbance": (1.0, lambda t: np.array([-30.0, 0.0]) if 0.2 <= t < 0.5 else np.zeros(2), 0.05, 2.0),
}


@pytest.mark.parametrize("scenario", list(SCENARIOS))
def test_path_velocity_control_stays_on_the_path_while_plain_tracking_leaves_it(nominal, scenario):
    robot, dynamics, trajectory = nominal
    fraction, disturbance, allowed_error, plain_factor = SCENARIOS[scenario]
    drive_limit = fraction * robot.effort_limit
    horizon = 3.0 * trajectory.duration + 0.5
    tracking = ComputedTorqueControl(dynamics, KP, KD, compensate_losses=True)

    def plain(t, q, qd):
        q_d, qd_d, qdd_d = (value[0] for value in trajectory.sample(np.array([t])))
        return tracking.torque(q, qd, q_d, qd_d, qdd_d)

    controller = PathVelocityControl(dynamics, trajectory, KP, KD, drive_limit, DT)
    cycles = round(horizon / DT)
    plain_q = run_drive_limited_loop(dynamics, plain, WAYPOINTS[0], drive_limit, DT, cycles, disturbance).positions
    pvc = run_drive_limited_loop(
        dynamics, lambda t, q, qd: controller.torque(q, qd), WAYPOINTS[0], drive_limit, DT, cycles, disturbance
    )
    pvc_q, pvc_tau = pvc.positions, pvc.torques
    plain_error, pvc_error = path_error(trajectory, plain_q).max(), path_error(trajectory, pvc_q).max()
    plain_arrival, pvc_arrival = arrival(plain_q), arrival(pvc_q)
    print(
        f"\n{scenario}: nominal T = {trajectory.duration:.3f} s; largest path error: plain {plain_error:.4f} rad, "
        f"PVC {pvc_error:.5f} rad; at the goal (within {GOAL_TOLERANCE} rad) after: plain {plain_arrival:.3f} s, "
        f"PVC {pvc_arrival:.3f} s; PVC limited sigma'' in {controller.limited_cycles} cycles, "
        f"largest |tau| / limit {np.abs(pvc_tau / drive_limit).max():.3f}"
    )
    assert pvc_arrival < horizon and pvc_arrival > trajectory.duration, "PVC reaches the goal, later than planned"
    assert pvc_error < allowed_error, f"PVC left the path by {pvc_error:.4g} rad"
    assert plain_error > plain_factor * pvc_error, f"plain tracking's path error {plain_error:.4g} rad"
    assert np.isinf(plain_arrival) or plain_error > 0.5, "plain tracking was meant to leave the path"
    assert controller.limited_cycles > 0


def test_the_torque_is_computed_torque_at_the_chosen_path_acceleration(nominal):
    """tau = beta_1 sigma'' + beta_2 equals ComputedTorqueControl (one RNEA of the whole commanded
    acceleration) at q_r = f(sigma), qd_r = f' sigma', qdd_r = f' sigma'' + f'' sigma'^2, and
    stays within the limits where they can be met."""
    robot, dynamics, trajectory = nominal
    limit = 0.5 * robot.effort_limit
    controller = PathVelocityControl(dynamics, trajectory, KP, KD, limit, DT)
    tracking = ComputedTorqueControl(dynamics, KP, KD, compensate_losses=True)
    controller.sigma, controller.sigma_rate = 0.4, 0.9
    q, qd = trajectory.path(0.4) + np.array([0.01, -0.02]), trajectory.path(0.4, 1) * 0.9 + np.array([0.05, 0.0])
    sigma, rate = controller.sigma, controller.sigma_rate
    tau = controller.torque(q, qd)
    acceleration = (controller.sigma_rate - rate) / DT
    f, tangent, curvature = trajectory.path(sigma), trajectory.path(sigma, 1), trajectory.path(sigma, 2)
    expected = tracking.torque(q, qd, f, tangent * rate, tangent * acceleration + curvature * rate**2)
    assert np.abs(tau - expected).max() < 1e-9 * np.abs(expected).max()
    assert np.all(np.abs(tau) <= limit * (1 + 1e-12))


def test_spline_timing_is_the_trajectory_in_normalized_time():
    """f(s) = q_d(t_0 + s T): f' and f'' by central differences of f (h = 1e-4), the profile 1 / T."""
    knots = [
        JointReference(np.array([0.1, -0.3]), np.array([0.5, 0.0]), np.zeros(2)),
        JointReference(np.array([0.9, 0.4]), np.array([-0.2, 0.7]), np.array([1.0, -2.0])),
        JointReference(np.array([1.2, 1.1]), np.zeros(2), np.zeros(2)),
    ]
    spline = JointSpline([2_000_000_000, 2_700_000_000, 3_500_000_000], knots, SplineDegree.QUINTIC)
    timing = SplineTiming(spline)
    assert timing.duration == 1.5 and np.allclose(timing.squared_speed, 1.0 / 1.5**2)
    np.testing.assert_allclose(timing.path(0.0), knots[0].positions)
    np.testing.assert_allclose(timing.path(1.0), knots[-1].positions)
    h = 1e-4
    for s in (0.2, 0.5, 0.81):
        central = (timing.path(s + h) - timing.path(s - h)) / (2 * h)
        second = (timing.path(s + h) - 2 * timing.path(s) + timing.path(s - h)) / h**2
        np.testing.assert_allclose(timing.path(s, 1), central, atol=1e-4)
        np.testing.assert_allclose(timing.path(s, 2), second, atol=1e-2)
    assert timing.path(np.array([0.2, 0.5])).shape == (2, 2)


def test_on_a_feasible_trajectory_path_velocity_control_keeps_the_time():
    """With the torque to spare, SplineTiming's sigma runs at 1 / T from the start (nothing
    binds) and the torque is computed torque at q_d(t): ComputedTorqueControl of the spline's sample."""
    robot = RobotModel.shipped("two_link_planar")
    dynamics = RigidBodyDynamics(robot)
    start = JointReference(np.array([-0.2, 0.2]), np.zeros(2), np.zeros(2))
    end = JointReference(np.array([0.3, 0.6]), np.zeros(2), np.zeros(2))
    spline = JointSpline([0, 2_000_000_000], [start, end], SplineDegree.QUINTIC)
    controller = PathVelocityControl(dynamics, SplineTiming(spline), KP, KD, robot.effort_limit, DT)
    tracking = ComputedTorqueControl(dynamics, KP, KD, compensate_losses=True)
    q, qd = start.positions + 0.01, np.array([0.05, -0.02])
    for cycle in range(1000):
        sample = spline.sample(round(cycle * DT * 1e9))
        expected = tracking.torque(q, qd, sample.positions, sample.velocities, sample.accelerations)
        tau = controller.torque(q, qd)
        np.testing.assert_allclose(tau, expected, atol=1e-6 * np.abs(expected).max())
        q, qd = sample.positions + 0.01, sample.velocities  # any state: the law is what is checked
    assert controller.limited_cycles == 0 and abs(controller.sigma - 1000 * DT / 2.0) < 1e-9
