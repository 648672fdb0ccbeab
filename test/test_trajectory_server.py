"""joint_trajectory_controller driven as MoveIt drives it: an rclpy ActionClient sends
FollowJointTrajectory goals to the node in front of robot_sim, in lockstep (the sim steps once
per command, the controller runs on sim time), so every run is reproducible.

The expected motion is scipy's CubicHermiteSpline through the goal's own points (a
MoveIt-like trajectory: positions and velocities, starting at rest at the robot's state).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
import yaml
from action_msgs.msg import GoalStatus
from builtin_interfaces.msg import Duration
from processes import logs, ros_args, running
from rclpy.action import ActionClient
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.serialization import deserialize_message
from scipy.interpolate import BPoly, CubicHermiteSpline
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from control_core.model import robots
from control_core.model.robot_model import RobotModel
from ros_adapters.messages import time_msg, time_ns

FollowJointTrajectory = pytest.importorskip("control_msgs.action").FollowJointTrajectory
from control_msgs.msg import JointTolerance, JointTrajectoryControllerState  # noqa: E402

from joint_controllers.trajectory_server import TrajectoryServerNode  # noqa: E402
from robot_sim.node import RobotSimNode  # noqa: E402

Result = FollowJointTrajectory.Result
NS = 1_000_000_000
ACTION = "/joint_trajectory_controller/follow_joint_trajectory"
WAIT = 60.0  # every wait's bound [s of wall time]; the machine may be loaded
START_DELAY = 2.0  # [s of sim time] from the latest state a test saw to its goal's start (the goal arrives before)
#: |q - q_d(t)| bound while tracking [rad]: the velocity interface's Euler step leaves ~dt |qdd| / (2 K_p).
TRACKING_TOLERANCE = {"velocity": 2e-3, "position": 1e-9, "effort": 2e-3}
#: (the position interface: exact, one step late; effort: computed torque on the exact model, K_p 400, K_d 40)
GOAL_TOLERANCE = 1e-3  # [rad] of every joint at the end
#: Once the lockstep loop runs: robot_sim steps once per command, and a state it resends while the
#: controller is slow (> lockstep_resend_period of wall time, which a loaded machine gives) gets the
#: same command again, marked with its time, which the sim ignores once it has stepped; quieted all
#: the same, so that these runs carry one command per step.
QUIET_RESENDS = Parameter("lockstep_resend_period", value=60.0)


class Rig:
    """robot_sim (lockstep) + joint_trajectory_controller (sim time) + an action client and a recorder."""

    def __init__(self, graph, robot: str, interface: str, sim: dict | None = None, **controller) -> None:
        self.graph = graph
        self.model = RobotModel.shipped(robot)
        self.states: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self.latest_ns = -1
        client_node = graph.node("moveit_like_client")
        client_node.create_subscription(JointState, "joint_states", self._record, 100)
        self.sim = graph.add(RobotSimNode, mode="lockstep", robot=robot, publish_tf=False, **(sim or {}))
        self.server = graph.add(
            TrajectoryServerNode, use_sim_time=True, robot=robot, command_interfaces=[interface], **controller
        )
        self.trajectories = client_node.create_publisher(
            JointTrajectory, "/joint_trajectory_controller/joint_trajectory", 10
        )
        self.client = ActionClient(client_node, FollowJointTrajectory, ACTION)
        graph.spin_until(self.client.server_is_ready, WAIT, f"the action server {ACTION}")
        graph.spin_until(lambda: self.sim.sim.steps > 5 and self.latest_ns >= 0, WAIT, "the sim stepping")
        self.sim.set_parameters([QUIET_RESENDS])

    def _record(self, message: JointState) -> None:
        stamp = time_ns(message.header.stamp)
        self.states[stamp] = (np.array(message.position), np.array(message.velocity))
        self.latest_ns = max(self.latest_ns, stamp)

    def send(self, goal, feedback: list | None = None):
        sent = self.client.send_goal_async(goal, feedback_callback=None if feedback is None else feedback.append)
        self.graph.spin_until(sent.done, WAIT, "the goal's acceptance")
        handle = sent.result()
        assert handle.accepted, "every goal is accepted (a bad one is then aborted with its reason)"
        return handle

    def result(self, handle):
        got = handle.get_result_async()
        self.graph.spin_until(got.done, WAIT, "the goal's result")
        return got.result()

    def run(self, goal, feedback: list | None = None):
        return self.result(self.send(goal, feedback))

    def positions_after(self, start_ns: int) -> tuple[np.ndarray, np.ndarray]:
        """Times [s] from start_ns and q (robot order) of every recorded state from then on."""
        stamps = sorted(stamp for stamp in self.states if stamp >= start_ns)
        return np.array([(s - start_ns) / NS for s in stamps]), np.array([self.states[s][0] for s in stamps])


def moveit_goal(
    names: list[str], times: list[float], positions: np.ndarray, velocities: np.ndarray, start_ns: int = 0
) -> FollowJointTrajectory.Goal:
    """A goal as MoveIt sends it: every point with positions and velocities, times from the start."""
    goal = FollowJointTrajectory.Goal()
    goal.trajectory.joint_names = list(names)
    goal.trajectory.header.stamp = time_msg(start_ns)
    goal.trajectory.points = [
        JointTrajectoryPoint(
            positions=[float(v) for v in p], velocities=[float(v) for v in v_], time_from_start=_duration(t)
        )
        for t, p, v_ in zip(times, positions, velocities, strict=True)
    ]
    goal.goal_tolerance = [JointTolerance(name=name, position=GOAL_TOLERANCE) for name in names]
    goal.goal_time_tolerance = _duration(1.0)
    return goal


def _duration(seconds: float) -> Duration:
    ns = round(seconds * NS)
    return Duration(sec=ns // NS, nanosec=ns % NS)


def waypoints(model: RobotModel, scale: float = 1.0) -> tuple[list[float], np.ndarray, np.ndarray]:
    """A smooth multi-point motion from the robot's initial state (at rest at both ends)."""
    times = [0.0, 0.6, 1.2, 2.0]
    offsets = scale * np.array([0.0, 0.25, 0.45, 0.5])[:, None] * np.where(np.arange(model.nq) % 2, -1.0, 1.0)
    positions = model.initial_positions + offsets
    velocities = np.gradient(positions, times, axis=0)
    velocities[[0, -1]] = 0.0
    return times, positions, velocities


def test_a_trajectory_from_the_current_state_is_tracked_and_ends_within_the_goal_tolerance_kr5_velocity(graph):
    check_tracking(graph, "kuka_kr5", "velocity")


def test_a_trajectory_from_the_current_state_is_tracked_two_link_effort(graph):
    check_tracking(graph, "two_link_planar", "effort")


def test_a_trajectory_from_the_current_state_is_tracked_kr5_position(graph):
    check_tracking(graph, "kuka_kr5", "position")


def test_a_trajectory_with_accelerations_is_followed_as_a_quintic_kr5_velocity(graph):
    """The quintic and the cubic through these points differ by up to 12 mrad, six times the tolerance."""
    check_tracking(graph, "kuka_kr5", "velocity", with_accelerations=True)


def check_tracking(graph, robot: str, interface: str, with_accelerations: bool = False) -> None:
    """SUCCESSFUL, q(t) within TRACKING_TOLERANCE of scipy's spline through the goal's points, the end within
    GOAL_TOLERANCE; cubic Hermite (CubicHermiteSpline) or, with accelerations, quintic (BPoly)."""
    rig = Rig(graph, robot, interface)
    times, positions, velocities = waypoints(rig.model)
    start_ns = rig.latest_ns + round(START_DELAY * NS)
    goal = moveit_goal(rig.model.joint_names, times, positions, velocities, start_ns)
    if with_accelerations:
        accelerations = np.gradient(velocities, times, axis=0)
        accelerations[[0, -1]] = 0.0
        for point, values in zip(goal.trajectory.points, accelerations, strict=True):
            point.accelerations = values.tolist()
        derivatives = np.stack([positions, velocities, accelerations], axis=-1)  # (points, joints, 3)
        joints = [BPoly.from_derivatives(times, derivatives[:, j]) for j in range(rig.model.nq)]

        def expected(t):
            return np.stack([spline(t) for spline in joints], axis=-1)
    else:
        expected = CubicHermiteSpline(times, positions, velocities)
    feedback: list = []
    handle = rig.send(goal, feedback)
    assert rig.latest_ns < start_ns, "the goal was accepted after its start time: raise START_DELAY"
    response = rig.result(handle)
    assert (response.status, response.result.error_code) == (GoalStatus.STATUS_SUCCEEDED, Result.SUCCESSFUL), (
        response.result.error_string
    )
    elapsed, q = rig.positions_after(start_ns)
    during = elapsed <= times[-1]
    # A position command sampled at t_k is where the sim is at t_k + dt: one step behind.
    lag = rig.sim.sim.dt if interface == "position" else 0.0
    error = np.max(np.abs(q[during] - expected(np.maximum(elapsed[during] - lag, 0.0))))
    spline = "quintic" if with_accelerations else "cubic"
    print(f"{robot} {interface} {spline}: max |q - q_d(t)| = {error:.3g} rad over {times[-1]} s")
    assert error < TRACKING_TOLERANCE[interface], f"tracking error {error:.3g} rad on the {interface} interface"
    assert np.max(np.abs(q[-1] - positions[-1])) <= GOAL_TOLERANCE
    assert feedback and list(feedback[-1].feedback.joint_names) == rig.model.joint_names
    last = feedback[-1].feedback
    np.testing.assert_allclose(
        np.array(last.desired.positions) - last.actual.positions, last.error.positions, atol=1e-12
    )


def test_a_goal_with_the_joints_reordered_moves_the_robot_exactly_as_in_order():
    """Two fresh graphs, the same goal in the robot's order and reversed: the same states, to the bit."""
    from graph import Graph

    runs = []
    for order in (slice(None), slice(None, None, -1)):
        with Graph() as graph:
            rig = Rig(graph, "kuka_kr5", "velocity")
            times, positions, velocities = waypoints(rig.model)
            names = rig.model.joint_names[order]
            start_ns = rig.latest_ns + round(START_DELAY * NS)
            goal = moveit_goal(names, times, positions[:, order], velocities[:, order], start_ns)
            response = rig.run(goal)
            assert response.result.error_code == Result.SUCCESSFUL, response.result.error_string
            elapsed, q = rig.positions_after(start_ns)
            runs.append(q[elapsed <= times[-1] + 0.2])
    np.testing.assert_array_equal(runs[1], runs[0])


def two_link_urdf(effort_limit: float) -> str:
    """The shipped two-link arm's URDF with both joints' effort limits set to effort_limit [N m]."""
    urdf = Path(robots.urdf_path("two_link_planar")).read_text()
    assert urdf.count('effort="100.0"') == 2
    return urdf.replace('effort="100.0"', f'effort="{effort_limit}"')


@pytest.mark.parametrize(
    ("effort_limit", "path_tolerance", "error_code"),
    [
        (100.0, 0.05, Result.SUCCESSFUL),
        (40.0, 0.05, Result.PATH_TOLERANCE_VIOLATED),
        (40.0, -1.0, Result.GOAL_TOLERANCE_VIOLATED),  # -1 removes the path check (and the default): late
    ],
)
def test_a_swing_the_weakened_motors_cannot_follow_violates_its_tolerances(
    graph, effort_limit, path_tolerance, error_code
):
    """A 0.7 s swing needs up to 66 N m at joint 1 (inverse dynamics of the cubic): the URDF's 100 N m
    follow it; 40 N m hold the arm against gravity (28 N m) but fall behind."""
    home = RobotModel.shipped("two_link_planar").initial_positions.tolist()
    sim = {"robot_description": two_link_urdf(effort_limit), "initial_positions": home}
    rig = Rig(graph, "two_link_planar", "effort", sim=sim, **{"constraints.joint_1.trajectory": 0.01})
    q0 = rig.states[rig.latest_ns][0]  # MoveIt's first point: the current state
    np.testing.assert_allclose(q0, home, atol=1e-9)  # held by computed torque against gravity
    target = q0 + np.array([0.8, -0.4])
    goal = moveit_goal(rig.model.joint_names, [0.0, 0.7], np.array([q0, target]), np.zeros((2, 2)))
    goal.path_tolerance = [JointTolerance(name=name, position=path_tolerance) for name in rig.model.joint_names]
    goal.goal_time_tolerance = _duration(0.1)
    response = rig.run(goal)
    result = response.result
    assert result.error_code == error_code, result.error_string
    assert np.all(np.abs(rig.sim.sim.effort) <= effort_limit)
    if error_code == Result.SUCCESSFUL:
        assert response.status == GoalStatus.STATUS_SUCCEEDED
        return
    assert response.status == GoalStatus.STATUS_ABORTED
    print(f"{effort_limit} N m: {result.error_string}")
    if error_code == Result.GOAL_TOLERANCE_VIOLATED:
        assert result.error_string.startswith("0.1") and "after the trajectory's end" in result.error_string
        return
    error = float(re.search(r"position error (-?[0-9.]+) exceeds the tolerance 0.05", result.error_string)[1])
    assert 0.05 < abs(error) < 0.07, "the violation is caught in the cycle it happens"


def test_with_path_velocity_control_the_weakened_swing_keeps_its_path_tolerance_and_succeeds_late(graph):
    """The swing above at 40 N m with `path_velocity_control` (the controller's model at 40 N m too):
    its time slows, the 0.05 rad path tolerance at the scaled time holds, and goal_time_tolerance
    (0.1 s) counts from the slowed end, so the late goal succeeds; feedback shows the scaled time."""
    home = RobotModel.shipped("two_link_planar").initial_positions.tolist()
    urdf = two_link_urdf(40.0)
    sim = {"robot_description": urdf, "initial_positions": home}
    rig = Rig(graph, "two_link_planar", "effort", sim=sim, robot_description=urdf, path_velocity_control=True)
    q0 = rig.states[rig.latest_ns][0]
    target = q0 + np.array([0.8, -0.4])
    goal = moveit_goal(rig.model.joint_names, [0.0, 0.7], np.array([q0, target]), np.zeros((2, 2)))
    goal.path_tolerance = [JointTolerance(name=name, position=0.05) for name in rig.model.joint_names]
    goal.goal_time_tolerance = _duration(0.1)
    start_ns, feedback = rig.latest_ns, []
    response = rig.run(goal, feedback)
    finished = (rig.latest_ns - start_ns) / NS
    assert response.result.error_code == Result.SUCCESSFUL, response.result.error_string
    assert finished > 0.7 + 0.1, f"the goal ended {finished:.3f} s after it was sent: it was not slowed"
    scaled = [time_ns(f.feedback.desired.time_from_start) / NS for f in feedback]
    stamps = [(time_ns(f.feedback.header.stamp) - start_ns) / NS for f in feedback]
    assert scaled[-1] < stamps[-1] - 0.1, "the feedback's desired time runs behind the clock"
    assert np.all(np.abs(rig.sim.sim.effort) <= 40.0)
    print(f"40 N m with path velocity control: succeeded {finished:.3f} s after the 0.7 s swing was sent")


def test_path_velocity_control_is_refused_off_the_effort_interface(graph):
    server = graph.add(TrajectoryServerNode, use_sim_time=True, robot="two_link_planar")
    refused = server.set_parameters_atomically([Parameter("path_velocity_control", value=True)])
    assert not refused.successful and "needs command_interfaces [effort]" in refused.reason, refused.reason
    assert server.get_parameter("path_velocity_control").value is False and not server.path_velocity_control


def test_a_new_goal_preempts_the_running_one_which_is_aborted_and_the_new_one_succeeds(graph):
    rig = Rig(graph, "kuka_kr5", "velocity")
    times, positions, velocities = waypoints(rig.model)
    first = rig.send(moveit_goal(rig.model.joint_names, [t * 2 for t in times], positions, velocities / 2))
    moving_from = rig.latest_ns
    graph.spin_until(lambda: rig.latest_ns > moving_from + NS, WAIT, "a second of the first goal")
    target = rig.model.initial_positions - 0.2
    second_points = np.array([target, target])
    second = moveit_goal(rig.model.joint_names, [0.8, 1.2], second_points, np.zeros_like(second_points))
    second_response = rig.run(second)
    first_response = rig.result(first)
    assert (first_response.status, first_response.result.error_code) == (GoalStatus.STATUS_ABORTED, Result.INVALID_GOAL)
    assert first_response.result.error_string == "Current goal cancelled due to new incoming action."
    assert (second_response.status, second_response.result.error_code) == (GoalStatus.STATUS_SUCCEEDED, 0), (
        second_response.result.error_string
    )
    assert np.max(np.abs(rig.sim.sim.q - target)) <= GOAL_TOLERANCE


def test_a_cancel_mid_motion_stops_the_robot_within_the_stop_duration(graph):
    rig = Rig(graph, "kuka_kr5", "velocity")
    stopped = rig.server.parameter_values["constraints.stopped_velocity_tolerance"]
    stop_duration = rig.server.parameter_values["stop_duration"]
    times, positions, velocities = waypoints(rig.model, scale=2.0)
    feedback: list = []
    handle = rig.send(moveit_goal(rig.model.joint_names, times, positions, velocities), feedback)
    graph.spin_until(
        lambda: feedback and np.max(np.abs(feedback[-1].feedback.actual.velocities)) > 0.3, WAIT, "the robot moving"
    )
    canceling = handle.cancel_goal_async()
    graph.spin_until(canceling.done, WAIT, "the cancel response")
    canceled_ns = rig.latest_ns  # the stop starts at this state or after it
    response = rig.result(handle)
    assert response.status == GoalStatus.STATUS_CANCELED
    graph.spin_until(lambda: rig.latest_ns > canceled_ns + 2 * round(stop_duration * NS), WAIT, "the stop")
    stamps = sorted(s for s in rig.states if s >= canceled_ns)
    speeds = np.array([np.max(np.abs(rig.states[s][1])) for s in stamps])
    assert speeds[0] > stopped, "the robot was moving when the cancel came"
    moving = np.flatnonzero(speeds >= stopped)
    time_to_stop = (stamps[moving[-1] + 1] - canceled_ns) / NS
    print(f"cancel at {speeds[0]:.3f} rad/s: every joint below {stopped} rad/s after {time_to_stop:.3f} s")
    # The stop (stop_duration long) starts at the first cycle after the cancel is accepted; the client's
    # latest state lags the sim by a few steps, so allow 0.1 s of sim time for that.
    assert time_to_stop <= stop_duration + 0.1, f"stopped after {time_to_stop} s"
    # Smooth: no joint loses more speed per step than the constant deceleration v_0 / stop_duration allows.
    velocities = np.array([rig.states[s][1] for s in stamps])
    dt = rig.sim.sim.dt
    allowed = np.abs(velocities[0]) * dt / stop_duration + 0.05 * np.abs(velocities[0]) + 1e-3
    assert np.all(np.abs(np.diff(velocities, axis=0)) <= allowed), "the robot stopped abruptly"


def bad_goals(model: RobotModel) -> list[tuple[str, int, str, FollowJointTrajectory.Goal]]:
    """(what, error code, words of the reason, goal) for each way a goal can be wrong."""
    names = model.joint_names
    times, positions, velocities = waypoints(model)

    def goal(**changes):
        g = moveit_goal(changes.get("names", names), changes.get("times", times), positions, velocities)
        for number, point in changes.get("points", {}).items():
            for field, values in point.items():
                setattr(g.trajectory.points[number], field, values)
        if "stamp" in changes:
            g.trajectory.header.stamp = time_msg(changes["stamp"])
        return g

    empty = goal()
    empty.trajectory.points = []
    outside = list(positions[2])
    outside[0] = float(model.upper[0]) + 0.1
    negative_tolerance = goal()
    negative_tolerance.path_tolerance = [JointTolerance(name=names[0], position=-0.5)]
    return [
        ("non-increasing times", Result.INVALID_GOAL, "increase strictly", goal(times=[0.0, 0.6, 0.6, 2.0])),
        ("wrong lengths", Result.INVALID_GOAL, "positions for", goal(points={1: {"positions": [0.1]}})),
        ("NaN", Result.INVALID_GOAL, "non-finite", goal(points={2: {"velocities": [float("nan")] * len(names)}})),
        ("unknown joint", Result.INVALID_JOINTS, "not among", goal(names=[*names[:-1], "elbow_9"])),
        ("duplicate joint", Result.INVALID_JOINTS, "named twice", goal(names=[*names[:-1], names[0]])),
        ("outside the limits", Result.INVALID_GOAL, "outside its limits", goal(points={2: {"positions": outside}})),
        ("no points", Result.INVALID_GOAL, "no points", empty),
        ("old header", Result.OLD_HEADER_TIMESTAMP, "before now", goal(stamp=1)),
        ("negative tolerance", Result.INVALID_GOAL, "must be >= 0 or -1", negative_tolerance),
    ]


def test_bad_goals_get_their_error_code_and_reason_nothing_moves_and_the_node_stays(graph):
    rig = Rig(graph, "kuka_kr5", "velocity")
    # The old-header goal starts at t = 1 ns and ends at 2 s: let the sim be past that.
    graph.spin_until(lambda: rig.latest_ns > 3 * NS, WAIT, "3 s of sim time")
    held = rig.sim.sim.q.copy()
    for what, code, words, goal in bad_goals(rig.model):
        response = rig.run(goal)
        result = response.result
        assert (response.status, result.error_code) == (GoalStatus.STATUS_ABORTED, code), (what, result.error_string)
        assert words in result.error_string and "\n" not in result.error_string, (what, result.error_string)
        np.testing.assert_array_equal(rig.sim.sim.q, held, err_msg=f"the robot moved after the {what} goal")
    # a partial goal with allow_partial_joints_goal false
    times, positions, velocities = waypoints(rig.model)
    partial = rig.run(moveit_goal(rig.model.joint_names[:2], times, positions[:, :2], velocities[:, :2]))
    assert (
        partial.result.error_code == Result.INVALID_JOINTS
        and "allow_partial_joints_goal" in partial.result.error_string
    )
    np.testing.assert_array_equal(rig.sim.sim.q, held)
    # still alive: a good goal runs
    good = rig.run(moveit_goal(rig.model.joint_names, times, positions, velocities))
    assert good.result.error_code == Result.SUCCESSFUL, good.result.error_string
    assert rig.server.counts["refused"] == len(bad_goals(rig.model)) + 1


def test_a_partial_goal_moves_its_joints_and_holds_the_others(graph):
    rig = Rig(graph, "kuka_kr5", "velocity", allow_partial_joints_goal=True)
    names = rig.model.joint_names
    q0 = rig.model.initial_positions
    target = q0[[1, 3]] + np.array([0.3, -0.4])
    goal = moveit_goal([names[3], names[1]], [1.0], np.array([target[::-1]]), np.zeros((1, 2)))
    assert rig.run(goal).result.error_code == Result.SUCCESSFUL
    q = rig.sim.sim.q
    np.testing.assert_array_equal(q[[0, 2, 4, 5]], q0[[0, 2, 4, 5]])
    assert np.max(np.abs(q[[1, 3]] - target)) <= GOAL_TOLERANCE


def test_a_trajectory_on_the_topic_replaces_the_running_goal(graph):
    rig = Rig(graph, "two_link_planar", "velocity")
    times, positions, velocities = waypoints(rig.model)
    running = rig.send(moveit_goal(rig.model.joint_names, [t * 3 for t in times], positions, velocities / 3))
    graph.spin_until(lambda: rig.trajectories.get_subscription_count() > 0, WAIT, "the topic's subscriber")
    target = rig.model.initial_positions + np.array([-0.3, 0.2])
    message = JointTrajectory(joint_names=rig.model.joint_names[::-1])
    message.points = [JointTrajectoryPoint(positions=target[::-1].tolist(), time_from_start=_duration(0.5))]
    rig.trajectories.publish(message)
    response = rig.result(running)
    assert (response.status, response.result.error_code) == (GoalStatus.STATUS_ABORTED, Result.INVALID_GOAL)
    assert "replaced" in response.result.error_string
    replaced_at = rig.latest_ns
    graph.spin_until(lambda: rig.latest_ns > replaced_at + NS, WAIT, "a second on the topic's trajectory")
    assert np.max(np.abs(rig.sim.sim.q - target)) < 1e-6


def test_the_controller_state_says_reference_feedback_error_and_output_and_a_bad_parameter_is_refused(graph):
    rig = Rig(graph, "two_link_planar", "velocity")
    states: list = []
    graph.node("state_listener").create_subscription(
        JointTrajectoryControllerState, "/joint_trajectory_controller/controller_state", states.append, 10
    )
    graph.spin_until(lambda: len(states) > 3, WAIT, "controller_state messages")
    state = states[-1]
    assert list(state.joint_names) == rig.model.joint_names
    np.testing.assert_allclose(state.reference.positions, rig.model.initial_positions, atol=1e-12)
    np.testing.assert_allclose(np.array(state.reference.positions) - state.feedback.positions, state.error.positions)
    assert len(state.output.velocities) == 2 and not state.output.positions
    before = dict(rig.server.parameter_values)
    refused = rig.server.set_parameters([Parameter("command_interfaces", value=["effort"])])
    assert not refused[0].successful and rig.server.parameter_values == before
    refused = rig.server.set_parameters([Parameter("constraints.goal_time", value=-1.0)])
    assert not refused[0].successful and "constraints.goal_time" in refused[0].reason
    taken = rig.server.set_parameters([Parameter("constraints.joint_1.goal", value=0.002)])
    assert taken[0].successful and rig.server.default_tolerances.goal.position[0] == 0.002


def send_across_processes(graph, client: ActionClient, goal: FollowJointTrajectory.Goal):
    """The accepted goal handle. server_is_ready() can hold before the server's side has matched the
    client's response reader (discovery across processes takes up to ~3 s here), and the acceptance
    is then lost: send again, at most 3 times (a repeat preempts the first copy, the same goal)."""
    for attempt in range(3):
        sent = client.send_goal_async(goal)
        try:
            graph.spin_until(sent.done, 10.0, "the goal's acceptance")
        except AssertionError:
            print(f"attempt {attempt + 1}: no answer to the goal within 10 s")
            continue
        return sent.result()
    raise AssertionError("three goals sent, none answered")


PROCESS_TRACKING_TOLERANCE = 5e-3  # [rad]
CONFIG_FILE = Path(__file__).resolve().parents[1] / "config" / "joint_trajectory_controller.yaml"


def flattened(tree: dict, prefix: str = "") -> dict:
    """A ros__parameters tree as ROS 2 names its parameters: nested keys joined by dots."""
    flat = {}
    for key, value in tree.items():
        name = f"{prefix}{key}"
        flat |= flattened(value, f"{name}.") if isinstance(value, dict) else {name: value}
    return flat


def test_the_shipped_parameter_file_loads_with_jtcs_nested_names(graph):
    expected = flattened(yaml.safe_load(CONFIG_FILE.read_text())["joint_trajectory_controller"]["ros__parameters"])
    node = TrajectoryServerNode(context=graph.context, cli_args=["--ros-args", "--params-file", str(CONFIG_FILE)])
    graph.nodes.append(node)
    assert "constraints.joint_a3.trajectory" in expected and "gains.joint_a6.p" in expected
    for name, value in expected.items():
        assert node.get_parameter(name).value == pytest.approx(value), name
        assert node.describe_parameter(name).description, f"{name} has no description"
    np.testing.assert_array_equal(node.default_tolerances.path.position, np.full(6, 0.05))


@pytest.mark.process
def test_the_executables_as_processes_follow_a_goal_from_an_action_client(graph, tmp_path):
    """robot_sim (lockstep) and joint_trajectory_controller (the shipped YAML, sim time) as processes:
    the same motion as in one process, whatever the machine's load."""
    model = RobotModel.shipped("kuka_kr5")
    states: dict[int, np.ndarray] = {}
    client_node = graph.node("process_client")
    client_node.create_subscription(
        JointState, "joint_states", lambda m: states.setdefault(time_ns(m.header.stamp), np.array(m.position)), 1000
    )
    controller_states: list = []  # the controller publishes one per joint state it has received
    client_node.create_subscription(
        JointTrajectoryControllerState, "/joint_trajectory_controller/controller_state", controller_states.append, 10
    )
    client = ActionClient(client_node, FollowJointTrajectory, ACTION)
    commands = {
        "robot_sim": ros_args(mode="lockstep", publish_tf=False),
        "joint_trajectory_controller": [*ros_args(use_sim_time=True), "--params-file", str(CONFIG_FILE)],
    }
    with running(commands, tmp_path):
        try:
            graph.spin_until(
                lambda: client.server_is_ready() and states and controller_states,
                WAIT,
                f"{ACTION}, joint_states and the controller's state",
            )
        except AssertionError as failure:
            raise AssertionError(f"{failure}\n{logs(tmp_path)}") from None
        parameters = AsyncParameterClient(client_node, "robot_sim")
        graph.spin_until(parameters.services_are_ready, WAIT, "robot_sim's parameter services")
        quieted = parameters.set_parameters([QUIET_RESENDS])
        graph.spin_until(quieted.done, WAIT, "lockstep_resend_period set")
        assert quieted.result().results[0].successful
        times, positions, velocities = waypoints(model)
        # Across processes the lockstep loop can run ~1000 steps while a goal is delivered.
        start_ns = max(states) + round(5 * START_DELAY * NS)
        goal = moveit_goal(model.joint_names, times, positions, velocities, start_ns)
        handle = send_across_processes(graph, client, goal)
        assert max(states) < start_ns, "the goal was accepted after its start time: raise the start delay"
        got = handle.get_result_async()
        graph.spin_until(got.done, WAIT, f"the goal's result\n{logs(tmp_path)}")
    result = got.result().result
    assert result.error_code == Result.SUCCESSFUL, f"{result.error_string}\n{logs(tmp_path)}"
    stamps = np.array(sorted(s for s in states if start_ns <= s <= start_ns + round(times[-1] * NS)))
    q = np.array([states[s] for s in stamps])
    error = np.max(np.abs(q - CubicHermiteSpline(times, positions, velocities)((stamps - start_ns) / NS)))
    print(f"two processes: max |q - q_d(t)| = {error:.3g} rad over {len(stamps)} states")
    # In one process this run gives 0.878 mrad, to the bit; across processes it did too in all but one
    # of ~20 runs here, which gave 2.7 mrad (the same error profile, 3.1 times larger; not explained).
    assert error < PROCESS_TRACKING_TOLERANCE, f"{error:.3g} rad\n{logs(tmp_path)}"
    assert np.max(np.abs(q[-1] - positions[-1])) <= GOAL_TOLERANCE


def test_in_lockstep_a_repeated_state_gets_the_same_command_again_marked_with_its_time_and_nothing_else(graph):
    """robot_sim repeats its state every lockstep_resend_period while no command comes, and steps
    once per command: the repeat says the answer was not taken (lost, refused, late). The server
    sends the same values again, marked with the state's time (which the sim takes only at that
    state), and does nothing else: no cycle, no controller_state. A new state is a new cycle."""
    node = graph.add(TrajectoryServerNode, robot="two_link_planar", use_sim_time=True)
    sent: list[Float64MultiArray] = []
    states: list[JointTrajectoryControllerState] = []
    node.command_publisher.publisher = type("Recorder", (), {"publish": lambda self, data: sent.append(data)})()
    node.state_publisher = type("Recorder", (), {"publish": lambda self, message: states.append(message)})()
    state = JointState(name=["joint_1", "joint_2"], position=[0.1, 0.2], velocity=[0.0, 0.0])
    state.header.stamp = time_msg(10_000_000)
    node.on_joint_states(state)
    node.on_joint_states(state)  # the resend
    first, again = (deserialize_message(data, Float64MultiArray) for data in sent)  # rclpy's reading of the bytes
    assert not first.layout.dim  # the plain command of every cycle
    assert [(d.label, d.size, d.stride) for d in again.layout.dim] == [("state_ns=10000000", 2, 2)]
    assert list(again.data) == list(first.data)
    assert len(states) == 1 and node.report()[2]["repeated_answers"] == 1
    state.header.stamp = time_msg(20_000_000)
    node.on_joint_states(state)
    assert len(sent) == 3 and not deserialize_message(sent[2], Float64MultiArray).layout.dim and len(states) == 2
