"""path_planner + robot_sim + joint_trajectory_controller move an arm around an obstacle with
nodes alone, in lockstep (one process, sim time): the planner's trajectory goes straight to the
controller's `~/joint_trajectory` (trajectory_topic), the controller tracks it, and the measured
joint path is checked against the collision module (CollisionChecker.clearance: coal's
distances) and the goal. Bad goals are refused with their reason, and nothing is published.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped
from rcl_interfaces.msg import Log
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from control_core.model.robot_model import Kinematics
from control_core.planning.collision import CollisionChecker
from control_core.references.pose_reference import PoseReference
from control_core.simulation.simulator import Interface
from control_core.world.description import shipped_world
from graph_tools.examples import example1_goal_positions
from ros_adapters.messages import pose_stamped, time_ns
from ros_adapters.node_support import WARN

pytest.importorskip("control_msgs.action")
from joint_controllers.trajectory_server import TrajectoryServerNode
from path_planning.node import PathPlannerNode
from robot_sim.node import RobotSimNode

WAIT = 120.0  # [s of wall time], every wait's bound: the machine may be loaded
NS = 1_000_000_000
MARGIN = 0.01
GOAL_TOLERANCE = 1e-3  # [rad], every joint at the end
CONTROLLER_TOPIC = "/joint_trajectory_controller/joint_trajectory"
#: Two-link start and goal on either side of the notes' disc: the straight motion cuts it.
TWO_LINK_START, TWO_LINK_GOAL = [-0.2, 0.2], [1.4, 2.5]


class PlanningRig:
    """robot_sim (lockstep) + joint_trajectory_controller + path_planner, and a test node."""

    def __init__(self, graph, robot: str, world: str, interface: str, start: list[float] | None, **planner) -> None:
        self.graph = graph
        self.states: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self.trajectories: list[JointTrajectory] = []
        probe = graph.node("planning_probe")
        probe.create_subscription(JointState, "joint_states", self._record, 100)
        probe.create_subscription(JointTrajectory, CONTROLLER_TOPIC, self.trajectories.append, 10)
        self.joint_goals = probe.create_publisher(JointState, "planning_goal", 10)
        self.pose_goals = probe.create_publisher(PoseStamped, "planning_goal_pose", 10)
        initial = {} if start is None else {"initial_positions": [float(v) for v in start]}
        self.sim = graph.add(RobotSimNode, mode="lockstep", robot=robot, publish_tf=False, **initial)
        self.controller = graph.add(
            TrajectoryServerNode, use_sim_time=True, robot=robot, command_interfaces=[interface]
        )
        self.planner = graph.add(
            PathPlannerNode, robot=robot, world=world, margin=MARGIN, trajectory_topic=CONTROLLER_TOPIC, **planner
        )
        graph.spin_until(
            lambda: self.planner.start is not None and self.sim.sim.steps > 5,
            WAIT,
            "the sim stepping, heard by the planner",
        )
        # A state the sim resends while the graph is slow would be stepped twice; a loaded machine is slow.
        self.sim.set_parameters([Parameter("lockstep_resend_period", value=60.0)])
        self.checker = CollisionChecker(self.planner.robot, shipped_world(world), margin=MARGIN)

    def _record(self, message: JointState) -> None:
        self.states[time_ns(message.header.stamp)] = (np.array(message.position), np.array(message.velocity))

    def send_joint_goal(self, names: list[str], positions: list[float]) -> None:
        self.joint_goals.publish(JointState(name=names, position=positions))

    def answered(self, goals: int) -> None:
        self.graph.spin_until(
            lambda: self.planner.counts["goals"] >= goals, WAIT, f"the planner's answer to goal {goals}"
        )

    def run_to(self, goal: np.ndarray, duration: float) -> tuple[np.ndarray, np.ndarray]:
        """Spin until the robot has been at the goal, at rest, past the trajectory's end; the
        states from the trajectory's arrival on: times [s] and q."""
        begin = max(self.states)
        end_ns = begin + round((duration + 0.5) * NS)

        def arrived() -> bool:
            latest = max(self.states)
            q, qd = self.states[latest]
            return latest >= end_ns and np.abs(q - goal).max() < GOAL_TOLERANCE and np.abs(qd).max() < 1e-2

        self.graph.spin_until(arrived, WAIT, f"the robot at {goal.tolist()} at rest")
        stamps = sorted(s for s in self.states if s >= begin)
        return np.array([(s - begin) / NS for s in stamps]), np.array([self.states[s][0] for s in stamps])


def test_the_two_link_arm_goes_around_the_notes_disc_on_the_effort_interface(graph):
    """Computed torque tracks the time-optimal trajectory (torques at 60 % of the URDF's 100 N m,
    leaving the feedback of the 100 Hz loop room: at 80 % the sim clamped 4 of 123 commands);
    the measured path keeps the margin, ends at the goal, and no torque was clamped.
    Measured: T = 0.824 s, clearance 0.0280 m (the plan's points 0.0277 m), error 6.5e-6 rad."""
    rig = PlanningRig(
        graph,
        "two_link_planar",
        "two_link_notes",
        "effort",
        TWO_LINK_START,
        planner="RRTConnect",
        torque_scaling_factor=0.6,
        seed=7,
    )
    goal = np.array(TWO_LINK_GOAL)
    assert not rig.checker.motion_is_free(np.array(TWO_LINK_START), goal, math.radians(0.25)), (
        "the straight motion was meant to cut the disc"
    )
    rig.send_joint_goal(["joint_2", "joint_1"], [goal[1], goal[0]])  # by name, in any order
    rig.answered(1)
    assert rig.planner.counts["planned"] == 1, rig.planner.last_failure
    graph.spin_until(lambda: rig.trajectories, WAIT, "the plan on the controller's topic")
    plan = rig.trajectories[-1]
    duration = time_ns(plan.points[-1].time_from_start) / NS
    graph.spin_until(lambda: len(rig.controller.spline.times_ns) > 2, WAIT, "the controller taking the plan")
    executed = rig.controller.spline  # the quintic spline the controller runs through the plan's points
    reference = [executed.sample(t).positions for t in range(executed.start_ns, executed.end_ns, 1_000_000)]
    reference_clearance = min(rig.checker.clearance(row) for row in reference)
    times, q = rig.run_to(goal, duration)
    clearance = min(rig.checker.clearance(row) for row in q)
    planned = np.array([p.positions for p in plan.points])
    planned_clearance = min(rig.checker.clearance(row) for row in planned)
    assert reference_clearance >= MARGIN, f"the controller's reference came {reference_clearance:.4g} m from the disc"
    assert clearance >= MARGIN, f"the arm came {clearance:.4g} m from the disc (margin {MARGIN} m)"
    assert np.abs(q[-1] - goal).max() < GOAL_TOLERANCE
    assert rig.sim.sim.counters[Interface.EFFORT].clamped == 0, "a torque beyond the URDF's limits was commanded"
    print(
        f"\ntwo-link: {len(plan.points)} points, T = {duration:.3f} s, {rig.planner.last_plan}; measured "
        f"clearance {clearance:.4f} m (plan {planned_clearance:.4f} m, the controller's reference at 1 ms "
        f"{reference_clearance:.4f} m), final error {np.abs(q[-1] - goal).max():.2e} "
        f"rad after {times[-1]:.2f} s"
    )


def test_the_kr5_reaches_a_pose_goal_around_the_box_on_the_table(graph):
    """Example 1's goal pose, in the kr5_table world: IK to a configuration clear of the table and
    the box, a path around the box, tracked on the velocity interface. (A loose time limit: OMPL
    took 141-1552 ms here as the load average went from 9 to 16.)"""
    rig = PlanningRig(graph, "kuka_kr5", "kr5_table", "velocity", None, seed=11, time_limit=10.0)
    robot = rig.planner.robot
    goal_q = example1_goal_positions(robot)
    kinematics = Kinematics(robot)
    kinematics.update(goal_q)
    placement = kinematics.placement(robot.frame_id(robot.default_end_effector))
    target = PoseReference(placement.translation.copy(), placement.rotation.copy())
    rig.pose_goals.publish(pose_stamped(target, 0, "base_link"))
    rig.answered(1)
    assert rig.planner.counts["planned"] == 1, rig.planner.last_failure
    graph.spin_until(lambda: rig.trajectories, WAIT, "the plan on the controller's topic")
    plan = rig.trajectories[-1]
    goal = np.array(plan.points[-1].positions)
    assert not rig.checker.motion_is_free(robot.initial_positions, goal, math.radians(0.25)), (
        "the straight motion to the IK solution was meant to cut the box"
    )
    duration = time_ns(plan.points[-1].time_from_start) / NS
    _, q = rig.run_to(goal, duration)
    kinematics.update(q[-1])
    reached = kinematics.placement(robot.frame_id(robot.default_end_effector))
    clearance = min(rig.checker.clearance(row) for row in q)
    assert clearance >= MARGIN, f"the KR5 came {clearance:.4g} m from the table or the box"
    assert np.linalg.norm(reached.translation - target.position) < 2e-3
    print(
        f"\nKR5: T = {duration:.3f} s, {rig.planner.last_plan}; measured clearance {clearance:.4f} m, "
        f"tool {np.linalg.norm(reached.translation - target.position) * 1e3:.2f} mm from the target"
    )


def test_bad_goals_are_refused_and_unplannable_ones_say_why(graph):
    rig = PlanningRig(
        graph,
        "two_link_planar",
        "two_link_notes",
        "effort",
        TWO_LINK_START,
        seed=3,
        ik_position_only=True,
        time_limit=0.1,
    )
    planner = rig.planner
    refusals = [
        (lambda: rig.send_joint_goal(["joint_1", "joint_2"], [math.nan, 0.0]), "not finite"),
        (lambda: rig.send_joint_goal(["joint_1", "elbow"], [0.0, 0.0]), "unknown joint(s) ['elbow']"),
        (lambda: rig.send_joint_goal(["joint_1"], [0.0]), "lacks joint(s) ['joint_2']"),
        (
            lambda: rig.pose_goals.publish(pose_stamped(PoseReference(np.zeros(3), np.eye(3)), 0, "map")),
            "frame_id 'map'",
        ),
    ]
    for number, (send, reason) in enumerate(refusals, start=1):
        send()
        graph.spin_until(lambda n=number: sum(planner.rejected.values()) >= n, WAIT, f"refusal {number}")
        assert reason in planner.last_rejection, planner.last_rejection
    no_paths = [
        (lambda: rig.send_joint_goal(["joint_1", "joint_2"], [math.pi / 2, math.pi / 2]), "the goal is in collision"),
        (lambda: rig.send_joint_goal(["joint_1", "joint_2"], [0.0, 4.0]), "outside the joint limits"),
        # beyond the disc's band of joint_1 (about 2.0-2.7 rad, where link 1 meets it): another region
        (lambda: rig.send_joint_goal(["joint_1", "joint_2"], [3.0, -0.5]), "no path found within 0.1 s"),
        (
            lambda: rig.pose_goals.publish(
                pose_stamped(PoseReference(np.array([3.0, 0.0, 0.0]), np.eye(3)), 0, "base_link")
            ),
            "beyond the arm's reach",
        ),
    ]
    for number, (send, reason) in enumerate(no_paths, start=1):
        send()
        rig.answered(number)
        assert reason in planner.last_failure, planner.last_failure
        status = planner.diagnostics.status()  # what /diagnostics carries
        values = {pair.key: pair.value for pair in status.values}
        assert status.level == WARN and reason in status.message and values["no_path"] == str(number)
    graph.spin_for(0.2)
    assert rig.trajectories == [] and planner.counts["planned"] == 0
    assert planner.internal_errors.count == 0
    # Parameters: a bad set is refused whole, a good one rebuilds the planner.
    timing = planner.trajectory_planner.timing
    refused = planner.set_parameters_atomically(
        [Parameter("acceleration_limits", value=[1.0, 2.0, 3.0]), Parameter("planner", value="PRM")]
    )
    assert not refused.successful and "one value per joint (2)" in refused.reason, refused.reason
    assert planner.trajectory_planner.timing is timing and planner.trajectory_planner.planner.name == "RRTConnect"
    assert planner.get_parameter("planner").value == "RRTConnect"
    accepted = planner.set_parameters(
        [Parameter("planner", value="PRM"), Parameter("acceleration_limits", value=[5.0])]
    )
    assert accepted[0].successful and planner.trajectory_planner.planner.name == "PRM"
    assert planner.trajectory_planner.timing.acceleration_limit.tolist() == [5.0, 5.0]


def no_path_reported(rig: PlanningRig, log: list, send, reason: str) -> None:
    """send() a goal; the planner answers 'no path' with `reason` in /diagnostics' status and in its
    log (/rosout), and publishes nothing."""
    goals = rig.planner.counts["goals"]
    send()
    rig.answered(goals + 1)
    rig.graph.spin_until(lambda: any(reason in entry.msg for entry in log), WAIT, f"'{reason}' on /rosout")
    status = rig.planner.diagnostics.status()
    assert status.level == WARN and reason in status.message, status.message
    assert rig.trajectories == [] and rig.planner.counts["planned"] == 0


@pytest.mark.parametrize(
    ("start", "reason"),
    [
        # link 2 ends at the disc's centre (-1, 1): the sim starts the arm inside the obstacle
        ([math.pi / 2, math.pi / 2], "the start is in collision"),
        # a free start; the tool target is the disc's centre, which every IK solution puts inside it
        (TWO_LINK_START, "IK found no collision-free configuration"),
    ],
)
def test_a_start_in_collision_and_an_ik_goal_inside_the_disc_say_why_in_diagnostics_and_the_log(graph, start, reason):
    rig = PlanningRig(
        graph, "two_link_planar", "two_link_notes", "effort", start, seed=5, ik_position_only=True, ik_attempts=4
    )
    log: list[Log] = []
    rig.graph.nodes[0].create_subscription(Log, "/rosout", log.append, 100)
    target = PoseReference(np.array([-1.0, 0.0, 1.0]), np.eye(3))  # the notes' (x, y) is base_link's (x, z)

    def send() -> None:
        if start == TWO_LINK_START:
            rig.pose_goals.publish(pose_stamped(target, 0, "base_link"))
        else:
            rig.send_joint_goal(["joint_1", "joint_2"], TWO_LINK_GOAL)

    no_path_reported(rig, log, send, reason)
