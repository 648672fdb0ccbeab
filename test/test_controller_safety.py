"""The controller's supervisor and failure detection, through the lockstep graph."""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState

from control_core.model.robot_model import Kinematics, RobotModel
from control_core.references.pose_reference import PoseReference
from graph_tools.examples import EXAMPLES
from kinematic_controller.node import KinematicControllerNode
from robot_sim.node import RobotSimNode
from ros_adapters.messages import pose_stamped
from task_publishers.constant_pose import ConstantPosePublisherNode

EXAMPLE = EXAMPLES["example1_linear"]
KR5 = RobotModel.shipped("kuka_kr5")


def end_effector_path(robot: RobotModel, positions: list[np.ndarray], frame: str) -> np.ndarray:
    kinematics = Kinematics(robot)
    path = []
    for q in positions:
        kinematics.update(q)
        path.append(kinematics.pose(robot.frame_id(frame)).position)
    return np.array(path)


def test_the_supervisor_stops_the_kr5_before_an_obstacle_on_its_path(graph):
    start = np.array([0.001067, 0.560361, 0.789613])
    target = start + np.array([-0.3, 0.2, -0.3])
    obstacle, radius, safety = (start + target) / 2, 0.05, 0.05
    sim = graph.add(RobotSimNode, mode="lockstep", **EXAMPLE.sim)
    controller = graph.add(
        KinematicControllerNode,
        use_sim_time=True,
        supervise=True,
        obstacles=[*obstacle.tolist(), radius],
        safety_distance=safety,
        **EXAMPLE.controller,
    )
    graph.add(ConstantPosePublisherNode, use_sim_time=True, **EXAMPLE.publisher_parameters)
    positions = []
    graph.node("monitor").create_subscription(
        JointState, "joint_states", lambda m: positions.append(np.array(m.position)), 100
    )
    graph.spin_until(lambda: sim.sim.steps >= 300, 60, "300 lockstep steps")
    clearance = np.linalg.norm(end_effector_path(KR5, positions, "tool0") - obstacle, axis=1) - radius
    assert clearance.min() >= safety - 1e-6, f"the end effector came within {clearance.min():.4f} m of the sphere"
    assert controller.supervisor.stop_count > 0
    _, message, _ = controller.report()
    assert "supervisor" in message and "obstacle_1" in message and "tool0" in message, message


def test_failure_detection_frees_a_stretched_arm_the_plain_law_cannot_move(graph):
    """two_link_planar stretched along world x, target on that axis: J_r has no row along it."""
    target = PoseReference(np.array([0.5, 0.0, 0.0]))
    runs = {}
    for detection in (False, True):
        sim = graph.add(
            RobotSimNode,
            mode="lockstep",
            robot="two_link_planar",
            initial_positions=[0.0, 0.0],
            enforce_joint_limits=False,
        )
        controller = graph.add(
            KinematicControllerNode,
            use_sim_time=True,
            robot="two_link_planar",
            task="position",
            failure_detection=detection,
        )
        client = graph.node(f"client_{detection}")
        targets = client.create_publisher(PoseStamped, "target_pose", 10)
        graph.spin_until(lambda t=targets: t.get_subscription_count() > 0, 10, "the controller")
        targets.publish(pose_stamped(target, 0, "base_link"))
        graph.spin_until(lambda s=sim: s.sim.steps >= 800, 60, "800 lockstep steps")
        runs[detection] = (np.max(np.abs(controller.last_task_value)), controller.recovery, controller.report())
        for node in (sim, controller, client):  # no longer spun: the next run's nodes do not hear these
            graph.executor.remove_node(node)
    stuck, _, _ = runs[False]
    freed, recovery, (_, _, values) = runs[True]
    assert stuck > 1.0, f"the plain law should stay stuck, max |r_i| = {stuck}"
    assert freed < 1e-3, f"after the random motion the law should reach the target, max |r_i| = {freed}"
    assert recovery.recovery_count >= 1 and "recoveries" in values["failure_detection"]
