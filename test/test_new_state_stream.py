"""The controller starts over on a new joint_states stream (wall time): states that resume after
more than 0.5 s of silence (a restarted sim, a link back up) are a new run, so a relative task
takes its offset anew from the first state of it, while within one stream it keeps the offset
of the first state. In-process, the states published by the test."""

from __future__ import annotations

import time

import numpy as np
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from control_core.model.robot_model import Kinematics, RobotModel
from kinematic_controller.node import NEW_STREAM_GAP, KinematicControllerNode
from ros_adapters.messages import time_msg

KR5 = RobotModel.shipped("kuka_kr5")
FRAMES = ("tool0", "link_3")


def _relative_position(q: np.ndarray) -> np.ndarray:
    """s_tool0 - s_link_3 in the world at q, from the forward kinematics."""
    kinematics = Kinematics(KR5)
    kinematics.update(q)
    return kinematics.pose(KR5.frame_id(FRAMES[0])).position - kinematics.pose(KR5.frame_id(FRAMES[1])).position


def test_a_relative_task_takes_its_offset_anew_on_a_new_state_stream(graph):
    controller = graph.add(
        KinematicControllerNode, tasks=["apart"], **{"apart.type": "relative_position", "apart.frames": list(FRAMES)}
    )
    probe = graph.node("probe")
    errors: list[np.ndarray] = []
    probe.create_subscription(Float64MultiArray, "task_error", lambda m: errors.append(np.array(m.data)), 100)
    states = probe.create_publisher(JointState, "joint_states", 10)
    targets = probe.create_publisher(PoseStamped, "target_pose", 10)
    for publisher in (states, targets):
        graph.spin_until(lambda p=publisher: p.get_subscription_count() > 0, 10, "the controller's subscriptions")
    target = PoseStamped()
    target.pose.orientation.w = 1.0  # a target for the source; the relative task ignores it
    targets.publish(target)
    graph.spin_until(lambda: controller.source == "target_pose", 5, "the target")

    def answer(q: np.ndarray) -> np.ndarray:
        count = len(errors)
        message = JointState(name=list(KR5.joint_names), position=q.tolist())
        message.header.stamp = time_msg(time.time_ns())
        states.publish(message)
        graph.spin_until(lambda: len(errors) > count, 5, "the task error for a state")
        return errors[-1]

    q_a = np.array(KR5.initial_positions, dtype=float)
    q_b = q_a + np.array([0.0, 0.3, -0.2, 0.0, 0.4, 0.0])
    np.testing.assert_allclose(answer(q_a), 0.0, atol=1e-12)  # the offset is taken from this state
    # The same stream (10 ms later): the offset of q_a is kept, r = rel(q_b) - rel(q_a).
    np.testing.assert_allclose(answer(q_b), _relative_position(q_b) - _relative_position(q_a), atol=1e-9)
    graph.spin_for(NEW_STREAM_GAP + 0.3)  # silence: the stream ends
    np.testing.assert_allclose(answer(q_b), 0.0, atol=1e-12)  # a new stream: the offset of q_b
    np.testing.assert_allclose(answer(q_a), _relative_position(q_a) - _relative_position(q_b), atol=1e-9)
