"""Time-optimal parametrization (toppra) against the notes' convex formulation (Verscheure et
al. 2009, in b = s'^2 and a = s'', solved with cvxpy and clarabel on the same grid), and the
sampled trajectory against the limits (pinocchio's RNEA at 1 ms steps)."""

from __future__ import annotations

import cvxpy as cp
import numpy as np
import pinocchio as pin
import pytest

from control_core.model.robot_model import RobotModel
from control_core.references.time_optimal import (
    DISCRETIZATION_MARGIN,
    ParametrizationError,
    TimeOptimalParametrization,
)

KR5_PATH = np.array(
    [
        [1.57, -1.57, 0.0, 0.0, 0.0, 0.0],
        [1.0, -1.2, 0.3, 0.5, 0.4, 0.2],
        [0.3, -0.8, -0.2, 1.0, -0.3, 1.0],
        [-0.5, -1.5, 0.2, 0.0, 0.6, -0.5],
    ]
)
TWO_LINK_PATH = np.array([[0.0, 0.0], [0.8, 0.6], [1.6, -0.4], [2.2, 0.3]])
CASES = {
    # the two-link: 100 N m at joint 1 binds with 20 rad/s^2
    "two_link_planar": (TWO_LINK_PATH, lambda robot: {"acceleration_limit": 20.0}),
    # the KR5 with its drives at 25 % of the URDF's peak torques: torque (A2) and acceleration bind
    "kuka_kr5": (KR5_PATH, lambda robot: {"acceleration_limit": 20.0, "torque_limit": 0.25 * robot.effort_limit}),
}


def parametrization(name: str) -> tuple[TimeOptimalParametrization, np.ndarray]:
    robot = RobotModel.shipped(name)
    waypoints, limits = CASES[name]
    return TimeOptimalParametrization(robot, **limits(robot)), waypoints


def convex_duration(problem: TimeOptimalParametrization, path, grid: np.ndarray) -> float:
    """min T = sum_k 2 ds_k / (sqrt(b_k) + sqrt(b_(k+1))) over b >= 0, a, with b_(k+1) = b_k + 2 a_k ds_k,
    b_0 = b_N = 0, and the limits at both ends of every interval (the same shrunk limits):
        |f'_i| sqrt(b) <= qd_max,  |f' a + f'' b| <= qdd_max,  |m a + c b + g| <= tau_max,
    m = H f', c = H f'' + C(f, f') f', g = G from RNEA: tau(s) = rnea(f, f' s', f' a + f'' b)."""
    model, data = problem.dynamics.model, problem.dynamics.data
    shrink = 1.0 - DISCRETIZATION_MARGIN
    q, dq, ddq = path(grid), path(grid, 1), path(grid, 2)
    n_points, n = q.shape
    zero = np.zeros(n)
    gravity = np.array([pin.rnea(model, data, q[k], zero, zero) for k in range(n_points)])
    inertia_term = np.array([pin.rnea(model, data, q[k], zero, dq[k]) for k in range(n_points)]) - gravity
    velocity_term = np.array([pin.rnea(model, data, q[k], dq[k], ddq[k]) for k in range(n_points)]) - gravity
    b, a, root = cp.Variable(n_points), cp.Variable(n_points - 1), cp.Variable(n_points)
    steps = np.diff(grid)
    constraints = [
        b >= 0,
        root >= 0,
        root <= cp.sqrt(b),
        b[0] == 0,
        b[-1] == 0,
        b[1:] == b[:-1] + 2 * cp.multiply(a, steps),
    ]
    for i in range(n):
        constraints.append(cp.multiply(dq[:, i] ** 2, b) <= (shrink * problem.velocity_limit[i]) ** 2)
        for point, speed in ((slice(0, -1), b[:-1]), (slice(1, None), b[1:])):
            if problem.acceleration_limit is not None:
                acceleration = cp.multiply(dq[point, i], a) + cp.multiply(ddq[point, i], speed)
                constraints.append(cp.abs(acceleration) <= shrink * problem.acceleration_limit[i])
            if problem.torque_limit is not None:
                torque = (
                    cp.multiply(inertia_term[point, i], a)
                    + cp.multiply(velocity_term[point, i], speed)
                    + gravity[point, i]
                )
                constraints.append(cp.abs(torque) <= shrink * problem.torque_limit[i])
    duration = cp.sum(cp.multiply(2 * steps, cp.inv_pos(root[:-1] + root[1:])))
    solved = cp.Problem(cp.Minimize(duration), constraints)
    solved.solve(solver=cp.CLARABEL)
    assert solved.status == cp.OPTIMAL, solved.status
    return float(solved.value)


@pytest.mark.parametrize("name", list(CASES))
def test_toppra_duration_equals_the_convex_formulation(name):
    problem, waypoints = parametrization(name)
    trajectory = problem.parametrize(waypoints)
    expected = convex_duration(problem, trajectory.path, trajectory.grid)
    assert trajectory.duration == pytest.approx(trajectory.times[-1], rel=1e-9)
    assert trajectory.duration == pytest.approx(expected, rel=0.01), (trajectory.duration, expected)


@pytest.mark.parametrize("name", list(CASES))
def test_the_trajectory_sampled_at_1_ms_keeps_every_limit(name):
    problem, waypoints = parametrization(name)
    trajectory = problem.parametrize(waypoints)
    times = np.arange(0.0, trajectory.duration, 1e-3)
    q, qd, qdd = trajectory.sample(times)
    model, data = problem.dynamics.model, problem.dynamics.data
    torques = np.array([pin.rnea(model, data, *state) for state in zip(q, qd, qdd, strict=True)])
    torque_ratio = np.abs(torques) / problem.torque_limit
    assert torque_ratio.max() <= 1.0, torque_ratio.max(axis=0)
    assert torque_ratio.max() > 0.98, "the torque limit must bind somewhere on this path"
    assert np.all(np.abs(qd) <= problem.velocity_limit)
    assert np.all(np.abs(qdd) <= problem.acceleration_limit)
    assert np.allclose(q[0], waypoints[0]) and np.allclose(
        trajectory.sample([trajectory.duration])[0][0], waypoints[-1]
    )
    assert np.allclose(qd[0], 0.0) and np.allclose(trajectory.sample([trajectory.duration])[1][0], 0.0, atol=1e-9)


def test_the_limit_curve_bounds_the_phase_plane_trajectory():
    problem, waypoints = parametrization("two_link_planar")
    trajectory = problem.parametrize(waypoints)
    limit = trajectory.limit_curve()
    speed = np.sqrt(trajectory.squared_speed)
    assert limit.shape == speed.shape and np.all(speed <= limit * (1 + 1e-6))
    assert np.max(speed / np.maximum(limit, 1e-9)) > 0.99, "a time-optimal s' touches the limit curve"


def test_infeasible_limits_and_bad_paths_are_refused():
    robot = RobotModel.shipped("kuka_kr5")
    with pytest.raises(ParametrizationError, match="no parametrization satisfies the limits"):
        TimeOptimalParametrization(robot, torque_limit=0.05 * robot.effort_limit).parametrize(KR5_PATH)  # < gravity
    problem = TimeOptimalParametrization(robot)
    with pytest.raises(ParametrizationError, match=r"waypoints must be \(k >= 2, 6\)"):
        problem.parametrize(KR5_PATH[:1])
    with pytest.raises(ParametrizationError, match="consecutive waypoints must differ"):
        problem.parametrize(KR5_PATH[[0, 0, 1]])
    with pytest.raises(ParametrizationError, match="torque limits must be finite and > 0"):
        TimeOptimalParametrization(robot, torque_limit=-1.0)
