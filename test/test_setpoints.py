"""Position and pose commands are setpoints (issue 11, defect 1): one message, as `ros2 topic
pub --once` sends, takes the robot all the way to its target at the velocity limits and holds
it there in real time, with no watchdog trip; the watchdog stops them only when
`watchdog_interfaces` names them (the old behaviour)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from geometry_msgs.msg import PoseStamped
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from control_core.model.robot_model import RobotModel
from control_core.references.pose_reference import PoseReference
from robot_sim.node import RobotSimNode
from ros_adapters.messages import pose_stamped

#: serial: the holds are judged by their count of states in a window of wall time, the stop short
#: of the target by a watchdog trip within ~40 ms of command_timeout.
pytestmark = pytest.mark.serial

COMMAND_TIMEOUT = 0.1  # [s], the default
HOLD = 0.5  # [s] the target is watched for once reached
#: The issue's command: `ros2 topic pub --once /position_commands ... "{data: [0.57,-1.57,0,0,0,0]}"`
#: (joint 1 goes 1 rad, 0.153 s at its 6.545 rad/s limit, longer than command_timeout).
ONE_SHOTS = {
    "kuka_kr5": np.array([0.57, -1.57, 0.0, 0.0, 0.0, 0.0]),
    "two_link_planar": np.array([2.5, -2.0]),  # 2.5 rad at 10 rad/s: 0.25 s
}


class Probe:
    """The sim's joint_states and a publisher on one command topic, matched."""

    def __init__(self, graph, topic: str, message_type: type) -> None:
        self.graph = graph
        self.states: list[np.ndarray] = []
        node = graph.node("probe")
        node.create_subscription(JointState, "joint_states", lambda m: self.states.append(np.array(m.position)), 1000)
        self.publisher = node.create_publisher(message_type, topic, 10)
        graph.spin_until(lambda: self.publisher.get_subscription_count() > 0, 10, f"robot_sim subscribed to {topic}")
        graph.spin_until(lambda: self.states, 10, "joint_states from robot_sim")

    def reach(self, reached, timeout: float, what: str) -> int:
        """Spin until the newest state satisfies `reached`; the index of that state."""
        self.graph.spin_until(lambda: reached(self.states[-1]), timeout, what)
        return len(self.states) - 1


def _travel_time(robot: RobotModel, start: np.ndarray, target: np.ndarray) -> float:
    """[s] to go from start to target with every joint at its velocity limit."""
    return float(np.max(np.abs(target - start) / robot.velocity_limit))


@pytest.mark.parametrize("robot_name", ONE_SHOTS)
def test_a_one_shot_position_command_reaches_its_target_and_holds_it(graph, robot_name):
    robot = RobotModel.shipped(robot_name)
    target = ONE_SHOTS[robot_name]
    sim = graph.add(RobotSimNode, mode="realtime", robot=robot_name, command_timeout=COMMAND_TIMEOUT)
    probe = Probe(graph, "position_commands", Float64MultiArray)
    travel = _travel_time(robot, probe.states[-1], target)
    assert travel > 1.5 * COMMAND_TIMEOUT, "the move must outlast command_timeout to test the watchdog"

    probe.publisher.publish(Float64MultiArray(data=target.tolist()))
    reached = probe.reach(lambda q: np.max(np.abs(q - target)) < 1e-9, travel + 5.0, f"q = {target.tolist()}")
    graph.spin_for(HOLD)
    held = probe.states[reached:]
    assert len(held) > 0.8 * HOLD / sim.sim.dt, f"only {len(held)} states in {HOLD} s"
    worst = max(np.max(np.abs(q - target)) for q in held)
    assert worst < 1e-9, f"the target was left by {worst:.3g} rad during the hold"
    assert not sim.watchdog_tripped and sim.sim.interface.value == "position"
    print(f"{robot_name}: one-shot position command reached {target.tolist()} (|e| <= {worst:.1e} rad), held {HOLD} s")


def test_a_one_shot_pose_command_reaches_the_pose_within_the_ik_tolerances_and_holds_it(graph):
    robot = RobotModel.shipped("kuka_kr5")
    sim = graph.add(RobotSimNode, mode="realtime", command_timeout=COMMAND_TIMEOUT)
    position_tolerance = sim.parameter_values["ik_position_tolerance"]
    orientation_tolerance = sim.parameter_values["ik_orientation_tolerance"]
    probe = Probe(graph, "pose_command", PoseStamped)
    # The target: pinocchio's forward kinematics at a configuration ~0.8 m of tool travel away.
    goal = probe.states[-1] + np.array([-1.2, 0.6, -0.6, 0.4, 0.8, -0.5])
    data = robot.model.createData()
    frame = robot.model.getFrameId(robot.default_end_effector)
    pin.framesForwardKinematics(robot.model, data, goal)
    target = pin.SE3(data.oMf[frame])

    def pose_error(q: np.ndarray) -> tuple[float, float]:
        """([m], [rad]): the distance and the rotation angle from the end effector at q to the target."""
        pin.framesForwardKinematics(robot.model, data, q)
        placement = data.oMf[frame]
        rotation = float(np.linalg.norm(pin.log3(target.rotation.T @ placement.rotation)))
        return float(np.linalg.norm(placement.translation - target.translation)), rotation

    start_distance = pose_error(probe.states[-1])[0]
    probe.publisher.publish(pose_stamped(PoseReference(target.translation, target.rotation), 0, robot.base_frame))
    graph.spin_until(lambda: sim.sim.counters["pose"].accepted == 1, 10, "the pose command taken")
    taken = len(probe.states)

    def within(q: np.ndarray) -> bool:
        distance, angle = pose_error(q)
        return distance <= position_tolerance and angle <= orientation_tolerance

    reached = probe.reach(within, 5.0, "the end effector at the target pose")
    steps = reached - taken
    assert steps * sim.sim.dt > 1.5 * COMMAND_TIMEOUT, f"the move took only {steps} steps: too short to test"
    graph.spin_for(HOLD)
    held = probe.states[reached:]
    errors = [pose_error(q) for q in held]
    assert all(d <= position_tolerance and a <= orientation_tolerance for d, a in errors), (
        f"left the pose during the hold: up to {max(d for d, _ in errors):.3g} m, {max(a for _, a in errors):.3g} rad"
    )
    assert np.max(np.abs(held[-1] - held[0])) < 1e-9 and not sim.watchdog_tripped
    print(
        f"one-shot pose command: {start_distance:.3f} m away at the start, "
        f"{errors[-1][0]:.1e} m and {errors[-1][1]:.1e} rad from it after {len(held) * 0.01:.2f} s of hold"
    )


def test_with_the_watchdog_on_position_a_one_shot_command_stops_short_after_command_timeout(graph):
    robot = RobotModel.shipped("kuka_kr5")
    target = ONE_SHOTS["kuka_kr5"]
    sim = graph.add(
        RobotSimNode,
        mode="realtime",
        command_timeout=COMMAND_TIMEOUT,
        watchdog_interfaces=["velocity", "position", "effort"],
    )
    probe = Probe(graph, "position_commands", Float64MultiArray)
    start = probe.states[-1]
    probe.publisher.publish(Float64MultiArray(data=target.tolist()))
    graph.spin_until(lambda: sim.watchdog_tripped, 5.0, "the watchdog to stop the position command")
    graph.spin_for(HOLD)
    stopped = probe.states[-1]
    remaining = np.max(np.abs(target - stopped))
    travelled = np.max(np.abs(stopped - start) / robot.velocity_limit)  # [s] at the velocity limit
    assert remaining > 0.1, f"the robot got within {remaining:.3g} rad of the target: the watchdog did not stop it"
    assert travelled > 0.0, "the robot never moved"
    assert np.max(np.abs(probe.states[-1] - probe.states[-10])) == 0.0, "the robot is not holding"
    print(f"watchdog on position: stopped at {stopped.round(4).tolist()} after {travelled:.3f} s at the limits")


def test_watchdog_interfaces_is_checked_when_set_and_a_live_change_takes_effect(graph):
    sim = graph.add(RobotSimNode, mode="realtime", command_timeout=COMMAND_TIMEOUT)
    assert sim.get_parameter("watchdog_interfaces").value == ["velocity", "effort"]
    refused = sim.set_parameters([Parameter("watchdog_interfaces", value=["velocity", "warp"])])[0]
    assert not refused.successful and "warp" in refused.reason and "\n" not in refused.reason
    assert sim.get_parameter("watchdog_interfaces").value == ["velocity", "effort"]

    assert sim.set_parameters([Parameter("watchdog_interfaces", value=["position"])])[0].successful
    probe = Probe(graph, "position_commands", Float64MultiArray)
    probe.publisher.publish(Float64MultiArray(data=ONE_SHOTS["kuka_kr5"].tolist()))
    graph.spin_until(lambda: sim.watchdog_tripped, 5.0, "the watchdog, now on position, to trip")
