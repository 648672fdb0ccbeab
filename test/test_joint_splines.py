"""JTC's splines, goal checks and tolerances in the ground, against scipy's splines and the goals' own numbers."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import BPoly, CubicHermiteSpline

from control_core.control.trajectory_tolerances import GoalMonitor, JointTolerance, SegmentTolerances
from control_core.references.joint_reference import JointReference
from control_core.references.joint_splines import JointSpline, SplineDegree
from control_core.references.trajectory_goal import (
    ControlledJoints,
    GoalError,
    GoalRefused,
    TrajectoryPoint,
    plan,
)

NS = 1_000_000_000
RNG = np.random.default_rng(15)
TIMES = [0.0, 0.4, 1.1, 1.5, 2.7]
JOINTS = ["a", "b", "c"]
LIMITS = np.array([-3.0, -3.0, -3.0]), np.array([3.0, 3.0, 3.0])


def knots(count: int, n: int = 3) -> list[JointReference]:
    return [JointReference(RNG.uniform(-1, 1, n), RNG.uniform(-2, 2, n), RNG.uniform(-5, 5, n)) for _ in range(count)]


def sample_times() -> np.ndarray:
    """Times on the nanosecond grid the spline samples on, the last knot excluded."""
    return np.round(np.linspace(TIMES[0], TIMES[-1], 397)[:-1] * NS) / NS


def sampled(spline: JointSpline, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    samples = [spline.sample(round(t * NS)) for t in times]
    return tuple(
        np.array([getattr(s, field) for s in samples]) for field in ("positions", "velocities", "accelerations")
    )


def test_cubic_segments_are_scipys_cubic_hermite_spline():
    points = knots(len(TIMES))
    spline = JointSpline([round(t * NS) for t in TIMES], points, SplineDegree.CUBIC)
    expected = CubicHermiteSpline(TIMES, [p.positions for p in points], [p.velocities for p in points])
    times = sample_times()
    q, qd, qdd = sampled(spline, times)
    np.testing.assert_allclose(q, expected(times), atol=1e-9)
    np.testing.assert_allclose(qd, expected(times, 1), atol=1e-8)
    np.testing.assert_allclose(qdd, expected(times, 2), atol=1e-7)


def test_quintic_segments_are_scipys_bernstein_polynomial_through_q_dq_ddq():
    points = knots(len(TIMES))
    spline = JointSpline([round(t * NS) for t in TIMES], points, SplineDegree.QUINTIC)
    times = sample_times()
    q, qd, qdd = sampled(spline, times)
    for j in range(3):
        expected = BPoly.from_derivatives(
            TIMES, [[p.positions[j], p.velocities[j], p.accelerations[j]] for p in points]
        )
        np.testing.assert_allclose(q[:, j], expected(times), atol=1e-9)
        np.testing.assert_allclose(qd[:, j], expected(times, 1), atol=1e-8)
        np.testing.assert_allclose(qdd[:, j], expected(times, 2), atol=1e-6)


def test_linear_segments_are_numpys_interpolation_with_constant_velocity():
    points = knots(len(TIMES))
    spline = JointSpline([round(t * NS) for t in TIMES], points, SplineDegree.LINEAR)
    times = sample_times()
    q, qd, qdd = sampled(spline, times)
    for j in range(3):
        values = [p.positions[j] for p in points]
        np.testing.assert_allclose(q[:, j], np.interp(times, TIMES, values), atol=1e-12)
        k = np.searchsorted(TIMES, times, side="right") - 1
        slopes = np.diff(values) / np.diff(TIMES)
        np.testing.assert_allclose(qd[:, j], slopes[k], atol=1e-9)
    assert np.all(qdd == 0.0)


def test_before_the_first_knot_it_holds_it_and_from_the_last_on_rests_there():
    points = knots(2)
    spline = JointSpline([NS, 2 * NS], points, SplineDegree.CUBIC)
    assert spline.sample(0) is points[0]
    after = spline.sample(5 * NS)
    np.testing.assert_array_equal(after.positions, points[1].positions)
    assert np.all(after.velocities == 0.0) and np.all(after.accelerations == 0.0)


def test_the_stop_decelerates_at_a_constant_rate_to_rest_within_its_duration():
    q0, v0, duration = np.array([0.1, -0.2]), np.array([1.0, -0.5]), 0.25
    stop = JointSpline.stop(3 * NS, q0, v0, round(duration * NS))
    for tau in (0.0, 0.05, 0.125, 0.2):
        sample = stop.sample(3 * NS + round(tau * NS))
        np.testing.assert_allclose(sample.positions, q0 + v0 * tau - v0 * tau**2 / (2 * duration), atol=1e-12)
        np.testing.assert_allclose(sample.velocities, v0 * (1 - tau / duration), atol=1e-12)
        np.testing.assert_allclose(sample.accelerations, -v0 / duration, atol=1e-9)
    rest = stop.sample(3 * NS + round(duration * NS))
    np.testing.assert_allclose(rest.positions, q0 + v0 * duration / 2, atol=1e-12)
    assert np.all(rest.velocities == 0.0)


# Goals ---------------------------------------------------------------------------------------
def controlled(allow_partial: bool = False) -> ControlledJoints:
    return ControlledJoints(JOINTS, JOINTS, *LIMITS, allow_partial=allow_partial)


REST = JointReference(np.array([0.1, 0.2, 0.3]), np.zeros(3), np.zeros(3))


def goal_plan(names, points, start_ns=0, now_ns=10 * NS, joints=None):
    return plan(names, start_ns, points, joints or controlled(), now_ns, REST, REST.positions)


def test_a_goal_runs_from_the_state_now_through_its_points_in_the_robots_order():
    points = [
        TrajectoryPoint(NS, [0.5, 0.6, 0.7], [0.1, 0.0, 0.0]),
        TrajectoryPoint(2 * NS, [0.9, 1.0, 1.1], [0.0, 0.0, 0.0]),
    ]
    reordered = [TrajectoryPoint(p.time_from_start_ns, p.positions[::-1], p.velocities[::-1]) for p in points]
    in_order, backwards = goal_plan(JOINTS, points), goal_plan(JOINTS[::-1], reordered)
    expected = CubicHermiteSpline(
        [10.0, 11.0, 12.0],
        [REST.positions, points[0].positions, points[1].positions],
        [REST.velocities, points[0].velocities, points[1].velocities],
    )
    for t in np.linspace(10.0, 12.0, 41):
        np.testing.assert_allclose(in_order.sample(round(t * NS)).positions, expected(t), atol=1e-9)
        np.testing.assert_array_equal(
            backwards.sample(round(t * NS)).positions, in_order.sample(round(t * NS)).positions
        )


def test_a_partial_goal_holds_the_joints_it_does_not_name():
    spline = goal_plan(["b"], [TrajectoryPoint(NS, [1.5])], joints=controlled(allow_partial=True))
    for t in (10.0, 10.5, 11.0, 12.0):
        sample = spline.sample(round(t * NS))
        assert (sample.positions[0], sample.positions[2]) == (0.1, 0.3)
    assert spline.sample(11 * NS).positions[1] == 1.5


def test_points_already_passed_are_dropped_and_the_spline_starts_at_the_state_now():
    points = [TrajectoryPoint(NS, [0.0, 0.0, 0.0]), TrajectoryPoint(4 * NS, [1.0, 1.0, 1.0])]
    spline = goal_plan(JOINTS, points, start_ns=8 * NS)  # point 0 was due at 9 s, now is 10 s
    assert spline.times_ns == [10 * NS, 12 * NS]
    np.testing.assert_array_equal(spline.sample(10 * NS).positions, REST.positions)
    np.testing.assert_array_equal(spline.sample(12 * NS).positions, [1.0, 1.0, 1.0])


GOOD = [TrajectoryPoint(NS, [0.5, 0.6, 0.7])]


@pytest.mark.parametrize(
    ("names", "points", "start_ns", "code", "words"),
    [
        ([], GOOD, 0, GoalError.INVALID_JOINTS, "names no joints"),
        (["a", "b", "b"], GOOD, 0, GoalError.INVALID_JOINTS, "'b' is named twice"),
        (["a", "b", "x"], GOOD, 0, GoalError.INVALID_JOINTS, "['x'] are not among"),
        (["a", "b"], [TrajectoryPoint(NS, [0.5, 0.6])], 0, GoalError.INVALID_JOINTS, "allow_partial_joints_goal"),
        (JOINTS, [], 0, GoalError.INVALID_GOAL, "no points"),
        (JOINTS, [TrajectoryPoint(NS, [0.5, 0.6])], 0, GoalError.INVALID_GOAL, "2 positions for 3 joints"),
        (JOINTS, [TrajectoryPoint(NS, [0.5, 0.6, 0.7], [1.0])], 0, GoalError.INVALID_GOAL, "1 velocities for 3"),
        (JOINTS, [TrajectoryPoint(NS, [0.5, np.nan, 0.7])], 0, GoalError.INVALID_GOAL, "non-finite positions"),
        (JOINTS, [GOOD[0], GOOD[0]], 0, GoalError.INVALID_GOAL, "increase strictly"),
        (JOINTS, [TrajectoryPoint(NS, [0.5, 3.5, 0.7])], 0, GoalError.INVALID_GOAL, "'b' at 3.5 is outside"),
        (JOINTS, [TrajectoryPoint(NS, [0, 0, 0], (), [1, 1, 1])], 0, GoalError.INVALID_GOAL, "no velocities"),
        (JOINTS, GOOD, 5 * NS, GoalError.OLD_HEADER_TIMESTAMP, "before now"),
    ],
)
def test_a_bad_goal_is_refused_with_its_code_and_a_one_line_reason(names, points, start_ns, code, words):
    with pytest.raises(GoalRefused) as refused:
        goal_plan(names, points, start_ns)
    assert refused.value.code is code and words in str(refused.value), str(refused.value)
    assert "\n" not in str(refused.value)


# Tolerances ----------------------------------------------------------------------------------
DEFAULTS = SegmentTolerances.defaults([0.1, 0.1, 0.1], [0.01, 0.0, 0.01], stopped_velocity=0.02, goal_time=0.5)


def test_a_goals_tolerance_replaces_the_default_above_zero_keeps_it_at_zero_and_removes_it_at_minus_one():
    tolerances = DEFAULTS.for_goal(
        JOINTS, [JointTolerance("a", 0.3), JointTolerance("b", 0.0), JointTolerance("c", -1.0)], [], 0.0
    )
    np.testing.assert_array_equal(tolerances.path.position, [0.3, 0.1, 0.0])
    np.testing.assert_array_equal(tolerances.goal.velocity, [0.02, 0.02, 0.02])
    assert tolerances.goal_time == 0.5 and DEFAULTS.for_goal(JOINTS, [], [], 2.0).goal_time == 2.0
    for bad in ([JointTolerance("a", -0.5)], [JointTolerance("z", 0.1)]):
        with pytest.raises(GoalRefused) as refused:
            DEFAULTS.for_goal(JOINTS, bad, [], 0.0)
        assert refused.value.code is GoalError.INVALID_GOAL


def test_the_monitor_reports_path_violations_then_success_or_lateness_at_the_end():
    spline = JointSpline([0, NS], [REST, JointReference(np.ones(3), np.zeros(3), np.zeros(3))], SplineDegree.CUBIC)
    monitor = GoalMonitor(spline, DEFAULTS, JOINTS, [0, 1, 2])
    halfway = spline.sample(NS // 2)
    assert monitor.check(NS // 2, halfway, halfway.positions, halfway.velocities) is None
    off = halfway.positions + np.array([0.0, 0.15, 0.0])
    outcome = monitor.check(NS // 2, halfway, off, halfway.velocities)
    assert outcome.error is GoalError.PATH_TOLERANCE_VIOLATED and "joint 'b' position error -0.15" in outcome.message
    end = spline.final
    assert monitor.check(NS, end, end.positions, np.zeros(3)).error is None
    assert monitor.check(NS, end, end.positions, np.full(3, 0.05)) is None  # still moving, within goal_time
    late = monitor.check(NS + 6 * NS // 10, end, end.positions, np.full(3, 0.05))
    assert late.error is GoalError.GOAL_TOLERANCE_VIOLATED and "velocity error" in late.message
