"""The planner in the views: the world's objects and a planned trajectory's tool path in the
meshcat scene (graph_tools.views.scene) and in live_view, checked through the scene's objects
(the recorder's tree), not screenshots: each object's pose against the world file's numbers,
the tool path against the two-link arm's closed-form forward kinematics."""

from __future__ import annotations

import numpy as np
import pytest
import umsgpack
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from control_core.model.robot_model import RobotModel
from control_core.model.two_link import TwoLinkArm
from control_core.world.description import shipped_world
from graph_tools.views.live_view import LiveViewNode
from graph_tools.views.scene import PLANNED_PATH, WORLD, RobotScene

TWO_LINK = RobotModel.shipped("two_link_planar")
#: A joint path around the notes' disc (the planner's kind of answer), (samples, 2) [rad].
PLAN = np.column_stack([np.linspace(-0.2, 1.4, 30), np.linspace(0.2, 2.5, 30) ** 1.5 / 2.5**0.5])


def closed_form_tool_path(q: np.ndarray) -> np.ndarray:
    """The two-link tool in base_link: the notes' (x, y) plane is base_link's x-z plane at y = 0."""
    x, y = TwoLinkArm().forward(q).T
    return np.column_stack([x, np.zeros_like(x), y])


def line_vertices(scene: RobotScene, name: str) -> np.ndarray:
    """The vertices (k, 3) of the polyline the scene holds at `name`, unpacked from its set_object command."""
    node = scene.recorder.tree
    for entry in ["meshcat", *name.split("/")]:
        node = node[entry]
    geometry = umsgpack.unpackb(node.object)["object"]["geometries"][0]
    position = geometry["data"]["attributes"]["position"]
    return np.frombuffer(position["array"].data, dtype=np.float32).reshape(-1, position["itemSize"])


def test_the_scene_draws_the_notes_disc_and_the_planned_tool_path():
    scene = RobotScene(TWO_LINK, world=shipped_world("two_link_notes"))
    disc = f"meshcat/{WORLD}/notes_obstacle"
    assert scene.recorder.has_object(disc)
    placement = scene.recorder.transform(disc)
    # the notes' circle r = 0.5 at (-1, 1): a cylinder centred at x = -1, z = 1, its axis (meshcat's
    # y axis of the geometry) normal to the arm's plane y = 0
    np.testing.assert_allclose(placement[:3, 3], [-1.0, 0.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(np.abs(placement[:3, 1]), [0.0, 1.0, 0.0], atol=1e-12)
    drawn = scene.draw_planned_path(PLAN)
    np.testing.assert_allclose(drawn, closed_form_tool_path(PLAN), atol=1e-12)
    np.testing.assert_allclose(line_vertices(scene, PLANNED_PATH), closed_form_tool_path(PLAN), atol=1e-6)


def test_live_view_draws_the_world_and_the_latest_planned_trajectory(graph):
    view = graph.add(LiveViewNode, serve=False, robot="two_link_planar", world="two_link_notes", rate=50.0)
    probe = graph.node("planned_view_probe")
    plans = probe.create_publisher(JointTrajectory, "joint_trajectory", 10)
    graph.spin_until(lambda: plans.get_subscription_count() > 0, 10, "live_view to subscribe")
    assert view.scene.recorder.has_object(f"meshcat/{WORLD}/notes_obstacle")
    # joints named in the other order, as a trajectory may
    message = JointTrajectory(joint_names=["joint_2", "joint_1"])
    message.points = [JointTrajectoryPoint(positions=[float(b), float(a)]) for a, b in PLAN]
    plans.publish(message)
    graph.spin_until(lambda: view.plans == 1, 10, "live_view to draw the plan")
    np.testing.assert_allclose(line_vertices(view.scene, PLANNED_PATH), closed_form_tool_path(PLAN), atol=1e-6)
    plans.publish(JointTrajectory(joint_names=["joint_1", "elbow"], points=[JointTrajectoryPoint(positions=[0, 0])]))
    graph.spin_until(lambda: view.rejected["joint_trajectory"] == 1, 10, "the bad trajectory refused")
    assert "lacks joints ['joint_2']" in view.last_rejection and view.plans == 1


def test_live_view_refuses_an_unknown_world(graph):
    with pytest.raises(Exception, match="world"):
        graph.add(LiveViewNode, serve=False, robot="two_link_planar", world="no_such_world")
