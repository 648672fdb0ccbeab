"""kinematic_controller as a node: targets from target_pose or reference, bad input refused."""

from __future__ import annotations

import math

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import MultiDOFJointTrajectory

from control_core.control.control_functions import LinearControl
from control_core.control.control_law import KinematicControlLaw
from control_core.control.outputs import limit_velocity
from control_core.model.robot_model import Kinematics, RobotModel
from control_core.references.pose_reference import PoseReference
from control_core.tasks import PoseTask
from kinematic_controller.node import KinematicControllerNode
from ros_adapters.messages import pose_stamped, reference_message

KR5 = RobotModel.shipped("kuka_kr5")


def state(q, names=None, stamp_sec=1):
    message = JointState(name=names or KR5.joint_names, position=list(q))
    message.header.stamp.sec = stamp_sec
    return message


def expected_command(q, target):
    kinematics = Kinematics(KR5)
    kinematics.update(np.asarray(q))
    u = KinematicControlLaw(PoseTask(KR5, "tool0"), LinearControl(2.0)).compute(kinematics, target).command
    return limit_velocity(u, KR5.velocity_limit)[0]


class Probe:
    def __init__(self, graph):
        node = graph.node("probe")
        self.graph = graph
        self.commands: list[np.ndarray] = []
        node.create_subscription(
            Float64MultiArray, "velocity_commands", lambda m: self.commands.append(np.array(m.data)), 10
        )
        self.states = node.create_publisher(JointState, "joint_states", 10)
        self.targets = node.create_publisher(PoseStamped, "target_pose", 10)
        self.references = node.create_publisher(MultiDOFJointTrajectory, "reference", 10)

    def wait_matched(self):
        publishers = (self.states, self.targets, self.references)
        self.graph.spin_until(lambda: all(p.get_subscription_count() for p in publishers), 10, "the controller")


def test_target_pose_gives_the_law_command_and_joint_states_order_does_not_matter(graph):
    controller = graph.add(KinematicControllerNode)
    probe = Probe(graph)
    probe.wait_matched()
    q = KR5.initial_positions + 0.1
    target = PoseReference(np.array([0.3, 0.4, 0.5]), np.eye(3))
    probe.targets.publish(pose_stamped(target, 0, "base_link"))
    graph.spin_until(lambda: controller.source == "target_pose", 5, "the target")
    order = [5, 3, 1, 0, 2, 4]
    names = [KR5.joint_names[i] for i in order] + ["gripper_joint"]  # a joint the model lacks is ignored
    probe.states.publish(state([*q[order], 0.7], names, stamp_sec=1))
    graph.spin_until(lambda: probe.commands, 5, "a velocity command")
    np.testing.assert_allclose(probe.commands[-1], expected_command(q, target), atol=1e-12)


def test_bad_states_and_targets_are_refused_counted_and_change_nothing(graph):
    controller = graph.add(KinematicControllerNode)
    probe = Probe(graph)
    probe.wait_matched()
    q = KR5.initial_positions
    good_target = PoseReference(np.array([0.3, 0.4, 0.5]), np.eye(3))
    probe.targets.publish(pose_stamped(good_target, 0, "base_link"))
    graph.spin_until(lambda: controller.source == "target_pose", 5, "the target")

    bad_states = [
        state(q[:5], KR5.joint_names[:5]),
        state([math.nan] * 6),
        JointState(name=KR5.joint_names, position=[0.0] * 3),
    ]
    wrong_frame = pose_stamped(good_target, 0, "map")
    not_unit = pose_stamped(good_target, 0, "base_link")
    not_unit.pose.orientation.w = 2.0
    nan_target = pose_stamped(good_target, 0, "base_link")
    nan_target.pose.position.x = math.nan
    other_tool = reference_message(good_target, 0, "base_link", "flange")
    empty = MultiDOFJointTrajectory()
    infinite = reference_message(PoseReference(np.array([math.inf, 0, 0])), 0, "base_link", "tool0")
    for count, message in enumerate(bad_states, start=1):  # one at a time: in wall time only the newest state is kept
        probe.states.publish(message)
        graph.spin_until(lambda n=count: controller.rejected["joint_states"] == n, 5, f"{count} bad states refused")
    for message in (wrong_frame, not_unit, nan_target):
        probe.targets.publish(message)
    for message in (other_tool, empty, infinite):
        probe.references.publish(message)
    graph.spin_until(lambda: sum(controller.rejected.values()) == 9, 5, "9 refusals")
    assert controller.rejected == {
        "joint_states": 3,
        "reference": 3,
        "target_pose": 3,
        "joint_reference": 0,
        "delta_twist_cmds": 0,
        "delta_joint_cmds": 0,
    }
    assert controller.source == "target_pose" and controller.constant_target is not None
    assert not probe.commands, "a bad input produced a command"
    probe.states.publish(state(q))
    graph.spin_until(lambda: probe.commands, 5, "a command for the good state")
    np.testing.assert_allclose(probe.commands[-1], expected_command(q, good_target), atol=1e-12)
    values = {kv.key: kv.value for kv in controller.diagnostics.status().values}
    assert values["rejected_references"] == "3" and values["last_rejection"]


def test_reference_stream_uses_the_newest_sample_not_after_the_state(graph):
    controller = graph.add(KinematicControllerNode)
    probe = Probe(graph)
    probe.wait_matched()
    early = PoseReference(np.array([0.3, 0.4, 0.5]))
    late = PoseReference(np.array([0.2, 0.5, 0.6]))
    probe.references.publish(reference_message(early, 1_000_000_000, "base_link", "tool0"))
    probe.references.publish(reference_message(late, 3_000_000_000, "", ""))
    graph.spin_until(lambda: len(controller.references) == 2, 5, "two reference samples")
    q = KR5.initial_positions
    probe.states.publish(state(q, stamp_sec=2))
    graph.spin_until(lambda: probe.commands, 5, "a command")
    np.testing.assert_allclose(probe.commands[-1], expected_command(q, early), atol=1e-12)


def test_velocity_limit_scales_the_whole_command_and_keeps_its_direction(graph):
    controller = graph.add(KinematicControllerNode)
    probe = Probe(graph)
    probe.wait_matched()
    q = KR5.initial_positions + 0.1  # close to the wrist singularity: a large u
    far = PoseReference(np.array([0.3, 0.4, 0.5]), np.eye(3))  # a large rotation away: u beyond the limits
    probe.targets.publish(pose_stamped(far, 0, "base_link"))
    graph.spin_until(lambda: controller.source == "target_pose", 5, "the target")
    probe.states.publish(state(q))
    graph.spin_until(lambda: probe.commands, 5, "a command")
    kinematics = Kinematics(KR5)
    kinematics.update(q)
    raw = KinematicControlLaw(PoseTask(KR5, "tool0"), LinearControl(2.0)).compute(kinematics, far).command
    sent = probe.commands[-1]
    assert np.max(np.abs(raw) / KR5.velocity_limit) > 1.0, "the test needs a command beyond the limits"
    assert np.max(np.abs(sent) / KR5.velocity_limit) == pytest.approx(1.0)
    np.testing.assert_allclose(sent / np.linalg.norm(sent), raw / np.linalg.norm(raw), atol=1e-12)
    assert 0.0 < controller.velocity_scale < 1.0


def test_in_wall_time_a_stalled_reference_stream_holds_its_last_sample(graph):
    controller = graph.add(KinematicControllerNode)
    probe = Probe(graph)
    probe.wait_matched()
    target = PoseReference(np.array([0.3, 0.4, 0.5]))
    probe.references.publish(reference_message(target, 1_000_000_000, "base_link", "tool0"))
    graph.spin_until(lambda: len(controller.references) == 1, 5, "one reference sample")
    q = KR5.initial_positions
    for second in (2, 3, 4):
        probe.states.publish(state(q, stamp_sec=second))
        graph.spin_until(lambda n=second: len(probe.commands) == n - 1, 5, f"a command for the state at {second} s")
    np.testing.assert_allclose(probe.commands[-1], expected_command(q, target), atol=1e-12)
