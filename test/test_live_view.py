"""live_view: joint_states, reference and target_pose into the scene; its server's page in Chromium."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin
import psutil
import pytest
from browser import orange_pixels, screenshot
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import MultiDOFJointTrajectory

from control_core.model.robot_model import Kinematics, RobotModel
from control_core.references.pose_reference import PoseReference
from graph_tools.views import meshcat_server
from graph_tools.views.live_view import LiveViewNode
from graph_tools.views.scene import END_EFFECTOR_PATH, REFERENCE_PATH, TARGET
from ros_adapters.messages import pose_stamped, reference_message

ROBOT = RobotModel.shipped("kuka_kr5")
LINK_6 = "meshcat/robot/visuals/link_6_0"


class Probe:
    """The test's publishers of joint_states, reference and target_pose."""

    def __init__(self, graph) -> None:
        node = graph.node("live_view_probe")
        self.node = node
        self.states = node.create_publisher(JointState, "joint_states", 10)
        self.references = node.create_publisher(MultiDOFJointTrajectory, "reference", 10)
        self.targets = node.create_publisher(PoseStamped, "target_pose", 10)

    def publish_state(self, q: np.ndarray, names: list[str] = ROBOT.joint_names) -> None:
        message = JointState(name=list(names), position=[float(v) for v in q])
        message.header.stamp = self.node.get_clock().now().to_msg()
        self.states.publish(message)

    def connected(self, view: LiveViewNode) -> bool:
        return all(p.get_subscription_count() > 0 for p in (self.states, self.references, self.targets))


def link_6_at(q: np.ndarray) -> np.ndarray:
    """The KR5's link_6 visual's pose at q (its cylinder sits 0.04 m along z of link_6)."""
    kinematics = Kinematics(ROBOT)
    kinematics.update(q)
    return (kinematics.placement(ROBOT.frame_id("link_6")) * pin.SE3(np.eye(3), np.array([0, 0, 0.04]))).homogeneous


def test_live_view_moves_the_robot_and_the_target_with_the_topics(graph):
    view = graph.add(LiveViewNode, serve=False, rate=50.0)
    probe = Probe(graph)
    graph.spin_until(lambda: probe.connected(view), 10, "live_view to subscribe")
    assert view.url is None
    rng = np.random.default_rng(3)
    for _ in range(3):
        q = rng.uniform(ROBOT.lower, ROBOT.upper)
        updates = view.updates
        probe.publish_state(q[::-1], ROBOT.joint_names[::-1])  # any joint order
        graph.spin_until(lambda: view.updates > updates, 5, "a scene update after joint_states")  # noqa: B023
        assert np.allclose(view.scene.recorder.transform(LINK_6), link_6_at(q), atol=1e-9)
    rotation = pin.utils.rotate("y", 0.4)
    for k, y in enumerate((0.0, 0.05, 0.1)):
        sample = PoseReference(np.array([0.5, y, 0.6]), rotation)
        probe.references.publish(reference_message(sample, k * 10_000_000, "base_link", "tool0"))
    graph.spin_until(
        lambda: len(view.scene.reference_path.points) == 3, 5, "three reference samples on the reference path"
    )
    target = view.scene.recorder.transform(f"meshcat/{TARGET}")
    assert np.allclose(target[:3, :3], rotation) and np.allclose(target[:3, 3], [0.5, 0.1, 0.6])
    probe.targets.publish(pose_stamped(PoseReference(np.array([0.3, -0.2, 0.7]), np.eye(3)), 0, "base_link"))
    graph.spin_until(
        lambda: np.allclose(view.scene.recorder.transform(f"meshcat/{TARGET}")[:3, 3], [0.3, -0.2, 0.7]),
        5,
        "the target frame at target_pose",
    )
    assert view.scene.recorder.has_object(f"meshcat/{END_EFFECTOR_PATH}")
    assert view.scene.recorder.has_object(f"meshcat/{REFERENCE_PATH}")
    assert len(view.scene.end_effector_path.points) == 3  # one per state


def test_live_view_draws_the_acrobot_from_joint_states(graph):
    """acrobot_spong's upper link and tip follow joint_states to pinocchio's forward kinematics."""
    acrobot = RobotModel.shipped("acrobot_spong")
    view = graph.add(LiveViewNode, serve=False, rate=50.0, robot="acrobot_spong")
    probe = Probe(graph)
    graph.spin_until(lambda: probe.connected(view), 10, "live_view to subscribe")
    data = acrobot.model.createData()
    geometry_data = pin.GeometryData(view.scene.visual_model)
    for q in (np.array([-np.pi / 2, 0.0]), np.array([0.4, -1.1])):  # hanging, then swung
        updates = view.updates
        probe.publish_state(q, acrobot.joint_names)
        graph.spin_until(lambda: view.updates > updates, 5, "a scene update after joint_states")  # noqa: B023
        pin.forwardKinematics(acrobot.model, data, q)
        pin.updateGeometryPlacements(acrobot.model, data, view.scene.visual_model, geometry_data)
        for visual in ("link_1_0", "link_2_1"):
            expected = geometry_data.oMg[view.scene.visual_model.getGeometryId(visual)].homogeneous
            drawn = view.scene.recorder.transform(f"meshcat/robot/visuals/{visual}")
            assert np.allclose(drawn, expected, atol=1e-9), f"{visual} at q = {q}"


def test_live_view_refuses_bad_joint_states_and_keeps_the_robot(graph):
    view = graph.add(LiveViewNode, serve=False)
    probe = Probe(graph)
    graph.spin_until(lambda: probe.connected(view), 10, "live_view to subscribe")
    before = view.scene.recorder.transform(LINK_6)
    bad = (([0.1, 0.2], ["joint_a1", "joint_a2"]), ([float("nan")] * 6, ROBOT.joint_names))  # missing joints, NaN
    for count, (q, names) in enumerate(bad, start=1):
        probe.publish_state(q, names)  # one at a time: live_view keeps only the newest state
        graph.spin_until(lambda: view.rejected["joint_states"] == count, 5, f"{count} refused joint_states")  # noqa: B023
    graph.spin_for(0.1)
    assert np.array_equal(view.scene.recorder.transform(LINK_6), before) and view.updates == 0


def test_live_view_refuses_an_unknown_end_effector_frame(graph):
    with pytest.raises(ValueError, match="end_effector_frame"):
        graph.add(LiveViewNode, serve=False, end_effector_frame="no_such_frame")


@pytest.mark.process
def test_the_live_page_shows_the_robot_in_chromium(graph, tmp_path):
    """live_view's own meshcat server (a child process, 127.0.0.1 only), its page in Chromium."""
    start = time.monotonic()
    view = graph.add(LiveViewNode)
    try:
        assert view.url.startswith("http://127.0.0.1:") and view.url.endswith("/static/"), view.url
        sockets = psutil.Process(view.window.server_proc.pid).net_connections(kind="inet")
        addresses = [c.laddr for c in sockets if c.status == psutil.CONN_LISTEN]
        assert len(addresses) == 2 and all(a.ip == "127.0.0.1" for a in addresses), addresses  # http and ZeroMQ
        probe = Probe(graph)
        graph.spin_until(lambda: probe.connected(view), 10, "live_view to subscribe")
        probe.publish_state(ROBOT.initial_positions + 0.3)
        graph.spin_until(lambda: view.updates > 0, 5, "a scene update")
        image = screenshot(view.url, tmp_path / "live.png", budget_ms=3000)
        count = orange_pixels(image)
        print(f"live page: {count} orange pixels; {time.monotonic() - start:.2f} s with the server's start")
        assert count > 2000, f"expected the KR5's orange in > 2000 pixels of the live page, saw {count}"
    finally:
        process = view.window.server_proc
        graph.nodes.remove(view)
        graph.executor.remove_node(view)
        view.destroy_node()
    assert process.poll() is not None, "the meshcat server outlived live_view"


def process_alive(pid: int) -> bool:
    """Running (a zombie, exited but not reaped by whoever adopted it, is not)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, IndexError):
        return False
    return state != "Z"


@pytest.mark.process
def test_the_server_ends_when_its_parent_is_killed():
    script = (
        "from graph_tools.views import meshcat_server; import time; "
        "print(meshcat_server.start().server_proc.pid, flush=True); time.sleep(60)"
    )
    parent = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    try:
        server_pid = int(parent.stdout.readline())
    finally:
        parent.kill()
        parent.wait()
        parent.stdout.close()
    deadline = time.monotonic() + 2 * meshcat_server.PARENT_CHECK_PERIOD + 3
    while time.monotonic() < deadline and process_alive(server_pid):
        time.sleep(0.1)
    assert not process_alive(server_pid), "the meshcat server outlived its parent, killed with -9"


def test_live_view_draws_the_measured_force_from_the_sensor_frame(graph):
    """A `wrench` in tool0's axes: an arrow from tool0's origin along R f, force_scale |f| long."""
    from geometry_msgs.msg import WrenchStamped

    view = graph.add(LiveViewNode, serve=False, rate=50.0, force_scale=0.02)
    probe = Probe(graph)
    wrenches = probe.node.create_publisher(WrenchStamped, "wrench", 10)
    graph.spin_until(lambda: probe.connected(view) and wrenches.get_subscription_count() > 0, 10, "live_view")
    q = np.array([0.3, -1.2, 0.4, 0.2, 0.9, -0.5])
    probe.publish_state(q)
    graph.spin_until(lambda: view.shown_positions is not None, 5, "the state shown")
    message = WrenchStamped()
    message.header.frame_id = "tool0"
    message.wrench.force.x, message.wrench.force.y, message.wrench.force.z = 3.0, -4.0, 12.0
    wrenches.publish(message)
    graph.spin_until(lambda: view.scene.recorder.has_object("meshcat/force"), 5, "the force arrow")
    kinematics = Kinematics(ROBOT)
    kinematics.update(q)
    tool = kinematics.placement(ROBOT.frame_id("tool0"))
    force = tool.rotation @ np.array([3.0, -4.0, 12.0])  # |f| = 13 N: a 0.26 m arrow
    arrow = view.scene.recorder.transform("meshcat/force")
    np.testing.assert_allclose(arrow[:3, 1], 0.02 * force, atol=1e-12)
    np.testing.assert_allclose(arrow[:3, 3], tool.translation + 0.5 * 0.02 * force, atol=1e-12)
    message.header.frame_id = "gripper"
    wrenches.publish(message)
    graph.spin_until(lambda: view.rejected["wrench"] == 1, 5, "the unknown frame refused")
