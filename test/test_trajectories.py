"""Circle, Lemniscate, Waypoints and JointTrajectory: derivatives against finite differences of sample(t),
the planar curves against their vector formulas to the bit, continuity and exact hits at the waypoints,
the hold after the end, refusal of bad input."""

from __future__ import annotations

import itertools

import numpy as np
import pinocchio as pin
import pytest

from control_core.references.joint_reference import JointReference
from control_core.references.trajectories import PLANES, Circle, JointTrajectory, Lemniscate, Waypoints, minimum_jerk

STEP = 1e-6
SEEDS = range(5)


def pose_waypoints(count: int = 4, seed: int = 7) -> list[tuple[float, np.ndarray, np.ndarray]]:
    rng = np.random.default_rng(seed)
    times = np.cumsum(rng.uniform(0.5, 2.0, size=count)) - 1.0
    return [(float(t), rng.normal(size=3), pin.exp3(rng.normal(size=3))) for t in times]


def joint_waypoints(count: int = 4, n: int = 6, seed: int = 7) -> list[tuple[float, np.ndarray]]:
    rng = np.random.default_rng(seed)
    times = np.cumsum(rng.uniform(0.5, 2.0, size=count))
    return [(float(t), rng.uniform(-2.0, 2.0, size=n)) for t in times]


def jerk_bound(deltas_and_durations, epsilon):
    """max over segments of |d3s/dt3| |delta| epsilon = 60 |delta| epsilon / T^3.

    It bounds |a(t_k +- epsilon)| (the acceleration grows from 0 at a waypoint no faster than
    the jerk), and, with epsilon = h, the O(h) error of the central difference of the velocity
    at a waypoint, where the jerk jumps: 15 h (|delta_k| / T_k^3 + |delta_{k-1}| / T_{k-1}^3).
    """
    return max(60.0 * np.max(np.abs(delta)) * epsilon / duration**3 for delta, duration in deltas_and_durations)


def segments(points, value):
    """(value(p_{k+1}, p_k), t_{k+1} - t_k) per segment of the waypoints p_k = (t_k, ...)."""
    return [(value(p1, p0), p1[0] - p0[0]) for p0, p1 in itertools.pairwise(points)]


def position_change(p1, p0):
    return p1[1] - p0[1]


def rotation_change(p1, p0):
    return pin.log3(p1[2] @ p0[2].T)


def interior_times(times, per_segment=10):
    return [t for t0, t1 in itertools.pairwise(times) for t in np.linspace(t0, t1, per_segment + 2)[1:-1]]


def pose_finite_differences(trajectory, t, h=STEP):
    """(v, omega, a, alpha) by central differences: v from s_d, omega = log3(R(t+h) R(t-h)^T) / 2h,
    a and alpha from the sampled velocities."""
    before, after = trajectory.sample(t - h), trajectory.sample(t + h)
    return (
        (after.position - before.position) / (2 * h),
        pin.log3(after.rotation @ before.rotation.T) / (2 * h),
        (after.linear_velocity - before.linear_velocity) / (2 * h),
        (after.angular_velocity - before.angular_velocity) / (2 * h),
    )


def assert_pose_derivatives_match(trajectory, times, atol):
    worst = 0.0
    for t in times:
        sample = trajectory.sample(t)
        exact = (
            sample.linear_velocity,
            sample.angular_velocity,
            sample.linear_acceleration,
            sample.angular_acceleration,
        )
        for name, analytic, numeric in zip(
            ("linear velocity", "angular velocity", "linear acceleration", "angular acceleration"),
            exact,
            pose_finite_differences(trajectory, t),
            strict=True,
        ):
            error = np.max(np.abs(analytic - numeric))
            worst = max(worst, error)
            assert error <= atol, f"{name} at t = {t}: exact {analytic}, finite differences {numeric}"
    return worst


def test_minimum_jerk_scaling_is_the_quintic_with_rest_at_both_ends():
    assert minimum_jerk(0.0) == (0.0, 0.0, 0.0)
    assert minimum_jerk(1.0) == (1.0, 0.0, 0.0)
    assert minimum_jerk(0.5) == pytest.approx((0.5, 1.875, 0.0))
    for tau in np.linspace(0.05, 0.95, 19):
        _, ds, dds = minimum_jerk(tau)
        assert ds == pytest.approx((minimum_jerk(tau + STEP)[0] - minimum_jerk(tau - STEP)[0]) / (2 * STEP), abs=1e-8)
        assert dds == pytest.approx((minimum_jerk(tau + STEP)[1] - minimum_jerk(tau - STEP)[1]) / (2 * STEP), abs=1e-8)


@pytest.mark.parametrize("plane", ["xz", "xy", "zy"])
def test_lemniscate_is_gerono_with_exact_derivatives(plane):
    center, size = np.array([0.1, 0.6, 0.6]), 0.2
    lemniscate = Lemniscate(center, size, np.pi / 2, plane, phase=0.3)
    e1, e2 = np.eye(3)["xyz".index(plane[0])], np.eye(3)["xyz".index(plane[1])]
    times = np.linspace(0.0, 4.0, 41)
    for t in times:
        offset = lemniscate.sample(t).position - center
        x, y = offset @ e1, offset @ e2
        assert x**4 == pytest.approx(size**2 * (x**2 - y**2), abs=1e-15), "not on x^4 = a^2 (x^2 - y^2)"
        assert offset @ np.cross(e1, e2) == 0.0
    assert_pose_derivatives_match(lemniscate, times, atol=1e-8)
    np.testing.assert_allclose(Lemniscate(center, size, 1.0).sample(0.0).position, center)
    np.testing.assert_allclose(lemniscate.sample(0.0).position, lemniscate.sample(4.0).position, atol=1e-15)


def circle_formula(center, radius, w, phi, e1, e2, t):
    """s_d, ds_d/dt, d2s_d/dt2 of Circle's docstring, as numpy vectors."""
    angle = w * t + phi
    cos, sin = np.cos(angle), np.sin(angle)
    return (
        center + radius * (cos * e1 + sin * e2),
        radius * w * (-sin * e1 + cos * e2),
        -radius * w * w * (cos * e1 + sin * e2),
    )


def lemniscate_formula(center, a, w, phi, e1, e2, t):
    """s_d, ds_d/dt, d2s_d/dt2 of Lemniscate's docstring, as numpy vectors."""
    theta = w * t + phi
    return (
        center + a * np.sin(theta) * e1 + 0.5 * a * np.sin(2.0 * theta) * e2,
        a * w * (np.cos(theta) * e1 + np.cos(2.0 * theta) * e2),
        -a * w * w * (np.sin(theta) * e1 + 2.0 * np.sin(2.0 * theta) * e2),
    )


@pytest.mark.parametrize("plane", PLANES)
def test_planar_curves_are_their_vector_formulas_to_the_bit(plane):
    """sample(t) computes per component in floats; it must give the vector formula's very bits
    (signed zeros too: the lockstep graph is compared to the core loop to the bit)."""
    e1, e2 = np.eye(3)["xyz".index(plane[0])], np.eye(3)["xyz".index(plane[1])]
    center = np.array([0.1, -0.0, 0.6])
    times = [0.0, -0.0, 1e-9, *np.linspace(-50.0, 50.0, 401)]
    for w, phi in ((np.pi / 2, 0.0), (-2.0 * np.pi / 3, 1.3), (0.0, -0.0)):
        curves = (
            (Circle(0.2, center, w, plane, phase=phi), circle_formula),
            (Lemniscate(center, 0.2, w, plane, phase=phi), lemniscate_formula),
        )
        for curve, formula in curves:
            for t in times:
                sample = curve.sample(t)
                expected = formula(center, 0.2, w, phi, e1, e2, t)
                for name, value, exact in zip(
                    ("position", "linear velocity", "linear acceleration"),
                    (sample.position, sample.linear_velocity, sample.linear_acceleration),
                    expected,
                    strict=True,
                ):
                    assert value.dtype == np.float64 and value.tobytes() == exact.tobytes(), (
                        f"{curve!r} {name} at t = {t}: {value.tolist()}, the formula gives {exact.tolist()}"
                    )
                assert not sample.angular_velocity.any() and not sample.angular_acceleration.any()


@pytest.mark.parametrize("plane", ["xz", "yz"])
def test_circle_derivatives_equal_finite_differences(plane):
    circle = Circle(0.2, [0.0, 0.6, 0.6], np.pi / 2, plane, phase=0.4)
    for t in np.linspace(0.0, 4.0, 41):
        assert np.linalg.norm(circle.sample(t).position - circle.center) == pytest.approx(0.2, abs=1e-15)
    assert_pose_derivatives_match(circle, np.linspace(0.0, 4.0, 41), atol=1e-8)


def test_lemniscate_refuses_bad_parameters():
    with pytest.raises(ValueError, match="size"):
        Lemniscate([0, 0, 0], 0.0, 1.0)
    with pytest.raises(ValueError, match="plane"):
        Lemniscate([0, 0, 0], 0.2, 1.0, plane="xx")
    with pytest.raises(ValueError, match="center"):
        Lemniscate([0, 0], 0.2, 1.0)
    with pytest.raises(ValueError, match="rotation"):
        Lemniscate([0, 0, 0], 0.2, 1.0, rotation=2 * np.eye(3))
    with pytest.raises(ValueError, match="angular_speed"):
        Lemniscate([0, 0, 0], 0.2, float("nan"))


@pytest.mark.parametrize("seed", SEEDS)
def test_waypoints_derivatives_equal_finite_differences(seed):
    poses = pose_waypoints(5, seed=seed)
    waypoints = Waypoints(poses)
    assert_pose_derivatives_match(waypoints, interior_times(waypoints.times), atol=1e-7)
    # at a waypoint the jerk jumps, so the central difference of the velocity is off by O(h) there
    at_waypoints = max(jerk_bound(segments(poses, change), STEP) for change in (position_change, rotation_change))
    assert_pose_derivatives_match(waypoints, waypoints.times, atol=at_waypoints + 1e-8)


def test_waypoints_slerp_follows_the_geodesic_with_the_quintic_timing():
    (t0, s0, r0), (t1, s1, r1) = pose_waypoints(2)
    waypoints = Waypoints([(t0, s0, r0), (t1, s1, r1)])
    phi = pin.log3(r1 @ r0.T)
    for tau in np.linspace(0.0, 1.0, 11):
        s = minimum_jerk(tau)[0]
        sample = waypoints.sample(t0 + tau * (t1 - t0))
        np.testing.assert_allclose(pin.log3(sample.rotation @ r0.T), s * phi, atol=1e-12)
        np.testing.assert_allclose(sample.position, s0 + s * (s1 - s0), atol=1e-12)
    middle = waypoints.sample(0.5 * (t0 + t1))
    np.testing.assert_allclose(middle.angular_velocity, 1.875 / (t1 - t0) * phi, atol=1e-12)


def test_waypoints_are_hit_exactly_at_rest_and_the_motion_is_continuous_there():
    poses = pose_waypoints(4)
    waypoints = Waypoints(poses)
    bound = jerk_bound(segments(poses, position_change), 1e-7) + 1e-12
    angular_bound = jerk_bound(segments(poses, rotation_change), 1e-7) + 1e-12
    for time, position, rotation in poses:
        sample = waypoints.sample(time)
        assert np.array_equal(sample.position, position) and np.array_equal(sample.rotation, rotation)
        for rate in (
            sample.linear_velocity,
            sample.angular_velocity,
            sample.linear_acceleration,
            sample.angular_acceleration,
        ):
            assert not np.any(rate)
        before, after = waypoints.sample(time - 1e-7), waypoints.sample(time + 1e-7)
        for side in (before, after):
            np.testing.assert_allclose(side.position, position, atol=1e-9)
            np.testing.assert_allclose(side.rotation, rotation, atol=1e-9)
            np.testing.assert_allclose(side.linear_velocity, 0.0, atol=1e-9)
            np.testing.assert_allclose(side.angular_velocity, 0.0, atol=1e-9)
            np.testing.assert_allclose(side.linear_acceleration, 0.0, atol=bound)
            np.testing.assert_allclose(side.angular_acceleration, 0.0, atol=angular_bound)
    first, last = waypoints.sample(poses[0][0] - 3.0), waypoints.sample(poses[-1][0] + 100.0)
    assert np.array_equal(first.position, poses[0][1]) and not np.any(first.linear_velocity)
    assert np.array_equal(last.position, poses[-1][1]) and np.array_equal(last.rotation, poses[-1][2])
    assert not np.any(last.angular_velocity) and not np.any(last.angular_acceleration)


def test_waypoints_refuse_bad_input_with_a_clear_message():
    good = pose_waypoints(3)
    with pytest.raises(ValueError, match="strictly increasing"):
        Waypoints([good[0], good[2], good[1]])
    with pytest.raises(ValueError, match="strictly increasing"):
        Waypoints([good[0], (good[0][0], good[1][1], good[1][2])])
    with pytest.raises(ValueError, match=r"waypoint 1: position must have shape \(3,\)"):
        Waypoints([good[0], (good[1][0], np.zeros(2), good[1][2])])
    with pytest.raises(ValueError, match="waypoint 0: rotation must be a 3 x 3"):
        Waypoints([(0.0, np.zeros(3), np.eye(3)[:, :2])])
    with pytest.raises(ValueError, match="waypoint 0: rotation must be a rotation"):
        Waypoints([(0.0, np.zeros(3), np.diag([1.0, 1.0, -1.0]))])
    with pytest.raises(ValueError, match=r"\(time, position, rotation\)"):
        Waypoints([(0.0, np.zeros(3))])
    with pytest.raises(ValueError, match="time must be finite"):
        Waypoints([(float("nan"), np.zeros(3), np.eye(3))])
    with pytest.raises(ValueError, match="at least one"):
        Waypoints([])
    with pytest.raises(ValueError, match="sample time"):
        Waypoints(good).sample(float("inf"))


@pytest.mark.parametrize("seed", SEEDS)
def test_joint_trajectory_derivatives_equal_finite_differences_and_waypoints_are_hit(seed):
    points = joint_waypoints(4, seed=seed)
    trajectory = JointTrajectory(points)
    times = trajectory.times
    at_waypoints = jerk_bound(segments(points, position_change), STEP) + 1e-8  # the jerk jumps there: O(h)
    for t, acceleration_tolerance in [*((t, 1e-7) for t in interior_times(times)), *((t, at_waypoints) for t in times)]:
        sample = trajectory.sample(t)
        before, after = trajectory.sample(t - STEP), trajectory.sample(t + STEP)
        velocity = (after.positions - before.positions) / (2 * STEP)
        acceleration = (after.velocities - before.velocities) / (2 * STEP)
        np.testing.assert_allclose(sample.velocities, velocity, atol=1e-7, err_msg=f"velocity at t = {t}")
        np.testing.assert_allclose(
            sample.accelerations, acceleration, atol=acceleration_tolerance, err_msg=f"acceleration at t = {t}"
        )
    bound = jerk_bound(segments(points, position_change), 1e-7) + 1e-12
    for time, q in points:
        sample = trajectory.sample(time)
        assert np.array_equal(sample.positions, q)
        assert not np.any(sample.velocities) and not np.any(sample.accelerations)
        for side in (trajectory.sample(time - 1e-7), trajectory.sample(time + 1e-7)):
            np.testing.assert_allclose(side.positions, q, atol=1e-9)
            np.testing.assert_allclose(side.velocities, 0.0, atol=1e-9)
            np.testing.assert_allclose(side.accelerations, 0.0, atol=bound)
    held = trajectory.sample(times[-1] + 10.0)
    assert isinstance(held, JointReference) and np.array_equal(held.positions, points[-1][1])
    assert np.array_equal(trajectory.sample(times[0] - 1.0).positions, points[0][1])
    assert trajectory.dimension == 6


def test_joint_trajectory_refuses_bad_input_with_a_clear_message():
    good = joint_waypoints(3, n=2)
    with pytest.raises(ValueError, match="strictly increasing"):
        JointTrajectory([good[1], good[0]])
    with pytest.raises(ValueError, match=r"waypoint 1: q must have shape \(2,\)"):
        JointTrajectory([good[0], (good[1][0], np.zeros(3))])
    with pytest.raises(ValueError, match="waypoint 0: q must have a vector"):
        JointTrajectory([(0.0, np.zeros((2, 2)))])
    with pytest.raises(ValueError, match="waypoint 0: q must be finite"):
        JointTrajectory([(0.0, [0.0, float("nan")])])
    with pytest.raises(ValueError, match=r"\(time, q\)"):
        JointTrajectory([(0.0, np.zeros(2), np.eye(3))])
    with pytest.raises(ValueError, match="one length"):
        JointReference(np.zeros(2), np.zeros(3), np.zeros(2))
