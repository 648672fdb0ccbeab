"""joint_trajectory_controller's interpolation_method "none", as JTC's trajectory.cpp samples it:
before the first point the state the trajectory started from, for t_k <= t < t_{k+1} point k+1 as
given (nothing derived), after the last point the last one."""

from __future__ import annotations

import numpy as np
import pytest

from control_core.references.joint_reference import JointReference
from control_core.references.trajectory_goal import ControlledJoints, TrajectoryPoint, plan

NS = 1_000_000_000
JOINTS = ControlledJoints(["a", "b"], ["a", "b"], np.array([-3.0, -3.0]), np.array([3.0, 3.0]), False)
STATE = JointReference(np.array([0.1, 0.2]), np.array([0.0, 0.0]), np.zeros(2))
POINTS = [
    TrajectoryPoint(1 * NS, [1.0, -1.0], [0.5, 0.0], []),
    TrajectoryPoint(2 * NS, [2.0, -2.0], [0.0, 0.25], []),
    TrajectoryPoint(3 * NS, [1.5, 0.0], [0.0, 0.0], []),
]


def planned(now_ns: int, begin_ns: int = 10 * NS, interpolation: str = "none"):
    return plan(["a", "b"], begin_ns, POINTS, JOINTS, now_ns, STATE, STATE.positions, interpolation)


@pytest.mark.parametrize(
    ("offset", "expected"),
    [(0.0, None), (0.999, None), (1.0, 1), (1.5, 1), (2.0, 2), (2.999, 2), (3.0, 2), (5.0, 2)],
)
def test_none_holds_the_start_then_gives_each_next_point_as_given(offset, expected):
    """Started 10 s from now: before 11 s the state at the start; in [11, 12) s point 2; ...; after 13 s point 3."""
    spline = planned(now_ns=10 * NS)
    sample = spline.sample(10 * NS + round(offset * NS))
    if expected is None:
        np.testing.assert_array_equal(sample.positions, STATE.positions)
        return
    point = POINTS[expected]
    np.testing.assert_array_equal(sample.positions, point.positions)
    velocities = point.velocities if offset < 3.0 else [0.0, 0.0]  # from the end on: at rest (held)
    np.testing.assert_array_equal(sample.velocities, velocities)


def test_none_started_between_points_gives_the_next_point_at_once():
    """Now 1.5 s into the trajectory: point 1 is passed (dropped), point 2 is the next, as JTC samples it."""
    spline = planned(now_ns=11 * NS + NS // 2)
    np.testing.assert_array_equal(spline.sample(11 * NS + NS // 2).positions, POINTS[1].positions)
    np.testing.assert_array_equal(spline.sample(12 * NS).positions, POINTS[2].positions)


def test_splines_still_interpolate():
    spline = planned(now_ns=10 * NS, interpolation="splines")
    middle = spline.sample(11 * NS + NS // 2).positions
    assert np.all(middle != POINTS[1].positions) and np.all(middle != POINTS[2].positions)


def test_a_goal_with_interpolation_none_commands_each_next_point_through_the_action(graph):
    """Through the action, lockstep, KR5 on the position interface: the reference the controller
    commands (~/controller_state, one per state) is the next point's positions, never a blend."""
    pytest.importorskip("control_msgs.action")
    from action_msgs.msg import GoalStatus
    from control_msgs.msg import JointTrajectoryControllerState
    from test_trajectory_server import START_DELAY, Result, Rig, moveit_goal

    from ros_adapters.messages import time_ns

    rig = Rig(graph, "kuka_kr5", "position", interpolation_method="none")
    references: dict[int, np.ndarray] = {}
    monitor = graph.node("state_monitor")
    monitor.create_subscription(
        JointTrajectoryControllerState,
        "/joint_trajectory_controller/controller_state",
        lambda m: references.setdefault(time_ns(m.header.stamp), np.array(m.reference.positions)),
        100,
    )
    q0 = rig.states[rig.latest_ns][0]
    times_ns = [NS // 5, 2 * NS // 5, 3 * NS // 5]
    positions = q0 + np.outer([0.05, 0.1, 0.15], np.ones(rig.model.nq))
    start_ns = rig.latest_ns + round(START_DELAY * NS)
    goal = moveit_goal(rig.model.joint_names, [t / NS for t in times_ns], positions, np.zeros_like(positions), start_ns)
    response = rig.run(goal)
    assert (response.status, response.result.error_code) == (GoalStatus.STATUS_SUCCEEDED, Result.SUCCESSFUL)
    graph.spin_until(lambda: max(references) >= rig.latest_ns, 60.0, "the last controller_state")
    checked, last_offset = 0, -1
    for stamp in sorted(s for s in references if start_ns <= s <= start_ns + times_ns[-1] + NS // 5):
        offset = stamp - start_ns
        k = int(np.searchsorted(times_ns, offset, side="right"))
        expected = q0 if k == 0 else positions[min(k, 2)]
        np.testing.assert_array_equal(references[stamp], expected, err_msg=f"at {offset / NS:.3f} s into the goal")
        checked, last_offset = checked + 1, offset
    assert checked >= 60 and last_offset >= times_ns[-1], f"{checked} cycles checked, to {last_offset / NS} s"
    print(f"interpolation none: {checked} cycles, each reference the next point as given")
    np.testing.assert_allclose(rig.states[rig.latest_ns][0], positions[-1], atol=1e-12)


def test_a_multi_dof_goal_is_aborted_with_its_reason_and_nothing_moves(graph):
    pytest.importorskip("control_msgs.action")
    from test_trajectory_server import Result, Rig, moveit_goal
    from trajectory_msgs.msg import MultiDOFJointTrajectoryPoint

    rig = Rig(graph, "kuka_kr5", "velocity")
    q0 = rig.states[rig.latest_ns][0]
    goal = moveit_goal(rig.model.joint_names, [1.0], q0[None, :] + 0.1, np.zeros((1, rig.model.nq)))
    goal.multi_dof_trajectory.joint_names = ["base_joint"]
    goal.multi_dof_trajectory.points = [MultiDOFJointTrajectoryPoint()]
    response = rig.run(goal)
    print(response.result.error_string)
    assert response.result.error_code == Result.INVALID_GOAL
    assert "multi_dof_trajectory" in response.result.error_string
    latest = rig.latest_ns
    rig.graph.spin_until(lambda: rig.latest_ns > latest + NS // 2, 60.0, "0.5 s more")
    np.testing.assert_allclose(rig.states[rig.latest_ns][0], q0, atol=1e-12)
