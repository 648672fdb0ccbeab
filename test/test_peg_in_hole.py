"""Peg in hole (notes 001): hybrid force/position control with the peg-in-hole's selection matrix,
against pure position control of the same insertion, through the lockstep graph.

The set-up (config/worlds/kr5_hole.yaml, config/robots/kuka_kr5_peg.urdf,
config/kinematic_controller_peg_in_hole.yaml): a peg of radius r = 10 mm on the KR5's tool0, a
chamfer-less square hole 2 R = 21 mm wide (radial clearance c = R - r = 0.5 mm) and 30 mm deep,
walls and bottom of stiffness k = 1e5 N/m, friction 0.5. The peg's tip starts 5 mm above the rim,
on the hole's axis, tilted by theta = 3 deg about the horizontal axis 30 deg from x. The task frame:
origin at the peg's tip, axes of base_link (the hole's). Hybrid: f_z (wrench_reference +10 N, the
bottom's push), mu_x and mu_y (0) force-controlled, x, y and the rotation about z position-controlled.

What the geometry says (small angles, the tip held on the axis): the peg's side leans out by
tan(theta) cos(30 deg) = 0.0452 per metre above the tip towards -y, so the rim of the -y wall first
touches it at the depth h_1 = (c - (its cross-section's 0.01 mm beyond r)) / 0.0452 = 10.8 mm. Held at
3 deg down to the bottom (30 mm), the rim is pushed into its side by 30 * 0.0452 - 0.49 = 0.87 mm
(-y wall) and 30 * 0.0261 - 0.50 = 0.29 mm (+x wall), and the end face's low edge r sin(theta) =
0.52 mm into the bottom: k times those, 87, 29 and 52 N (with the walls' normals tilted by theta,
f_z = 57 N), and 3.1 N m about the tip. With mu_x, mu_y force-controlled the peg turns about its
tip instead: walls touching it at h above the tip hold it within c / h of the axis along each
wall's normal (tilt <= atan(sqrt(2) c / h), 1.4 deg at 29 mm), and the flat bottom lines the end
face up. The f_z loop crosses the 35 mm at v_max = 1 cm/s (3.5 s) and bottoms out with an
overshoot of at most about v_max / k_P = 20 N; at rest it presses f_ref / k = 0.1 mm into the
bottom. One contact point per pair (coal's deepest) stands for the flat end face on the flat
bottom: it flips between rim points, a moment of +-f_z r = 0.1 N m that the moment loop turns the
peg by k_P,mu 0.1 N m dt = 0.03 deg a step: the tilt at rest is of that order.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml
from geometry_msgs.msg import PoseStamped, WrenchStamped
from sensor_msgs.msg import JointState

from control_core.model.robot_model import Kinematics, RobotModel
from control_core.references.pose_reference import PoseReference
from control_core.world.description import shipped_world
from kinematic_controller.node import KinematicControllerNode
from robot_sim.node import RobotSimNode
from ros_adapters.messages import pose_stamped, time_ns
from ros_adapters.wrench import wrench_stamped
from task_publishers.waypoints import WaypointsPublisherNode

PEG, KR5 = RobotModel.shipped("kuka_kr5_peg"), RobotModel.shipped("kuka_kr5")
TIP, FLANGE = PEG.frame_id("peg_tip"), PEG.frame_id("tool0")
CONFIG = Path(__file__).resolve().parents[1] / "config" / "kinematic_controller_peg_in_hole.yaml"
PEG_RADIUS, PEG_LENGTH, HOLE_HALF_WIDTH = 0.01, 0.06, 0.0105  # [m]
HOLE_AXIS, RIM, BOTTOM, STIFFNESS = np.array([0.0, 0.6]), 0.42, 0.39, 1.0e5  # [m], [m], [m], [N/m]
#: The tool pointing down (tool0's z along -z of base_link), then tilted 3 deg about the axis 30 deg from x.
DOWN = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
TILT_AXIS = np.array([np.cos(np.radians(30.0)), np.sin(np.radians(30.0)), 0.0])
START_POSE = PoseReference(np.array([0.0, 0.6, RIM + 0.005]), pin.exp3(np.radians(3.0) * TILT_AXIS) @ DOWN)
#: q placing the tip at START_POSE (the README's initial_positions; checked below).
START = np.array([1.565477, -1.23576, 0.164241, -0.029012, 1.026524, -0.019783])
PRESS = 10.0  # [N] f_ref: the bottom's push up on the peg


def test_kuka_kr5_peg_is_the_kr5_with_a_cylindrical_peg_and_a_tip_frame():
    """Same joints, inertias, limits and rotor inertia as kuka_kr5 (the peg has no mass); tool0's collision
    is a cylinder r 10 mm, 60 mm long along tool0's z, and peg_tip is its end face's centre."""
    assert PEG.model.nq == KR5.model.nq == 6
    for joint in range(1, KR5.model.njoints):
        assert PEG.model.names[joint] == KR5.model.names[joint]
        assert PEG.model.jointPlacements[joint].isApprox(KR5.model.jointPlacements[joint], 1e-15)
        assert PEG.model.inertias[joint].isApprox(KR5.model.inertias[joint], 1e-15)
    for field in ("lowerPositionLimit", "upperPositionLimit", "velocityLimit", "effortLimit", "armature"):
        np.testing.assert_array_equal(getattr(PEG.model, field), getattr(KR5.model, field), err_msg=field)
    tip = PEG.model.frames[FLANGE].placement.actInv(PEG.model.frames[TIP].placement)
    assert tip.isApprox(pin.SE3(np.eye(3), np.array([0.0, 0.0, PEG_LENGTH])), 1e-15)
    geometry = pin.buildGeomFromUrdfString(PEG.model, PEG.urdf, pin.GeometryType.COLLISION)
    (peg,) = [g for g in geometry.geometryObjects if g.parentFrame == FLANGE]
    assert (peg.geometry.radius, 2 * peg.geometry.halfLength) == (PEG_RADIUS, PEG_LENGTH)
    on_tool0 = PEG.model.frames[FLANGE].placement.actInv(peg.placement)  # placement: in its joint's frame
    assert on_tool0.isApprox(pin.SE3(np.eye(3), np.array([0.0, 0.0, PEG_LENGTH / 2])), 1e-15)
    # the rest of the file is kuka_kr5's, word for word: only the tool, its comments and the names differ
    tool = r'<!--.*?-->|<link name="tool0">.*?</link>|<joint name="peg_tip_joint".*?</joint>|<link name="peg_tip"/>'
    strip = lambda text: re.sub(r"\s+", " ", re.sub(tool, "", text, flags=re.S))  # noqa: E731
    assert strip(PEG.urdf).replace("kuka_kr5_peg", "kuka_kr5") == strip(KR5.urdf)


def test_the_hole_and_the_start_are_where_the_demonstration_says():
    """kr5_hole's four walls leave a 21 mm square around x = 0, y = 0.6 m from the table top (z = 0.39 m) to
    z = 0.42 m; START puts the peg's tip 5 mm above the rim on the hole's axis, tilted 3 deg (to 1e-6 m, 1e-5 rad:
    START has six decimals)."""
    world = shipped_world("kr5_hole")
    walls = [world.object(f"wall_{side}") for side in ("minus_x", "plus_x", "minus_y", "plus_y")]
    inner = [
        wall.position[axis] - sign * np.array(wall.dimensions["size"])[axis] / 2
        for wall, axis, sign in zip(walls, (0, 0, 1, 1), (-1, 1, -1, 1), strict=True)
    ]
    np.testing.assert_allclose(inner, [-HOLE_HALF_WIDTH, HOLE_HALF_WIDTH, 0.6 - HOLE_HALF_WIDTH, 0.6 + HOLE_HALF_WIDTH])
    table = world.object("table")
    assert table.position[2] + table.dimensions["size"][2] / 2 == pytest.approx(BOTTOM)
    for wall in walls:
        assert wall.position[2] + np.array([-0.5, 0.5]) * wall.dimensions["size"][2] == pytest.approx([BOTTOM, RIM])
        assert wall.contact.stiffness == table.contact.stiffness == STIFFNESS
    kinematics = Kinematics(PEG)
    kinematics.update(START)
    tip = kinematics.placement(TIP)
    np.testing.assert_allclose(tip.translation, START_POSE.position, atol=1e-6)
    assert np.linalg.norm(pin.log3(tip.rotation.T @ START_POSE.rotation)) < 1e-5
    assert tilt_degrees(tip.rotation) == pytest.approx(3.0, abs=1e-4)


def test_the_readme_runs_the_same_insertion():
    """The README's command lines hold START, START_POSE (its quaternion) and the waypoints of the descent."""
    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    section = readme[readme.index("**Peg in hole**") :]
    numbers = lambda text: np.array(re.findall(r"-?\d+\.\d+", text), dtype=float)  # noqa: E731
    np.testing.assert_array_equal(numbers(re.search(r"initial_positions:=(\[.*?\])", section)[1]), START)
    orientation = numbers(re.search(r"orientation: (\{.*?\})", section)[1])
    assert np.linalg.norm(pin.log3(pin.Quaternion(orientation).normalized().matrix().T @ START_POSE.rotation)) < 1e-6
    position = numbers(re.search(r"position: (\{.*?\})", section)[1])
    np.testing.assert_array_equal(position, START_POSE.position)
    waypoints = numbers(re.search(r'"positions:=(\[.*?\])', section)[1])
    np.testing.assert_allclose(waypoints, [*START_POSE.position, *START_POSE.position[:2], BOTTOM], atol=1e-15)
    rpy = numbers(re.search(r"orientations_rpy:=(\[.*?\])", section)[1]).reshape(2, 3)
    for angles in rpy:
        assert np.linalg.norm(pin.log3(pin.rpy.rpyToMatrix(angles).T @ START_POSE.rotation)) < 1e-6


def tilt_degrees(rotation: np.ndarray) -> float:
    """The angle [deg] between the peg's axis (tool0's z) and the hole's (-z of base_link)."""
    return float(np.degrees(np.arccos(np.clip(-rotation[2, 2], -1.0, 1.0))))


def insert(graph, cycles: int, **controller) -> np.ndarray:
    """Per state: t, the tip's position, its tilt [deg], and the sensor's wrench moved to the tip in base_link
    axes [f; mu] (NaN where the state had none). force_control none: the reference is waypoints_publisher's
    descent to the bottom in 3.5 s; otherwise a target_pose at the start pose. wrench_reference: PRESS up."""
    values = yaml.safe_load(CONFIG.read_text())["kinematic_controller"]["ros__parameters"]
    node = graph.add(KinematicControllerNode, use_sim_time=True, **{**values, **controller})
    helper = graph.node("insertion")
    wrenches: dict[int, WrenchStamped] = {}
    history = []
    helper.create_subscription(WrenchStamped, "wrench", lambda m: wrenches.__setitem__(time_ns(m.header.stamp), m), 100)

    def on_state(message: JointState) -> None:
        kinematics = Kinematics(PEG)
        kinematics.update(np.array(message.position))
        tip, wrench = kinematics.placement(TIP), wrenches.pop(time_ns(message.header.stamp), None)
        at_tip = np.full(6, np.nan)
        if wrench is not None:  # the sensor's [f; mu] at tool0, by pinocchio's SE3 action: world axes, about the tip
            w = wrench.wrench
            sensed = pin.Force(np.array([w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z]))
            at_tip = pin.SE3(np.eye(3), tip.translation).actInv(kinematics.placement(FLANGE).act(sensed)).vector
        history.append((time_ns(message.header.stamp) * 1e-9, *tip.translation, tilt_degrees(tip.rotation), *at_tip))

    helper.create_subscription(JointState, "joint_states", on_state, 100)
    force_reference = helper.create_publisher(WrenchStamped, "wrench_reference", 10)
    graph.spin_until(lambda: force_reference.get_subscription_count() > 0, 10, "the wrench_reference subscription")
    force_reference.publish(wrench_stamped(np.array([0, 0, PRESS, 0, 0, 0]), "base_link", 0))
    graph.spin_until(lambda: node.desired_wrench is not None, 10, "the wrench reference")
    if node.parameter_values["force_control"] == "none":
        rpy = pin.rpy.matrixToRpy(START_POSE.rotation).tolist()
        bottom = START_POSE.position - [0.0, 0.0, RIM + 0.005 - BOTTOM]
        graph.add(
            WaypointsPublisherNode,
            use_sim_time=True,
            times=[0.0, 3.5],
            positions=[*START_POSE.position, *bottom],
            orientations_rpy=rpy * 2,
        )
    else:
        poses = helper.create_publisher(PoseStamped, "target_pose", 10)
        graph.spin_until(lambda: poses.get_subscription_count() > 0, 10, "the target_pose subscription")
        poses.publish(pose_stamped(START_POSE, 0, "base_link"))
        graph.spin_until(lambda: node.source == "target_pose", 10, "the target")
    graph.add(
        RobotSimNode,
        mode="lockstep",
        robot="kuka_kr5_peg",
        world="kr5_hole",
        wrench_sensor_frame="tool0",
        initial_positions=START.tolist(),
    )
    graph.spin_until(lambda: len(history) >= cycles, 120, f"{cycles} states")
    return np.array(history[:cycles])


def test_hybrid_force_position_control_inserts_the_tilted_peg_and_lines_it_up(graph):
    """Hybrid, f_z mu_x mu_y force-controlled. Measured (load ~8): the -y wall first felt 10.9 mm deep (geometry:
    10.8 mm); on the walls at most 3.2 N and 0.054 N m while the peg turns (the moment loop's lag, theta' / k_P
    with theta' = v_max tan(theta) / h_1, bounds it by 0.08 N m, 7.5 N); the bottom felt 3.54 s after the start
    (35 mm at v_max: 3.5 s) at 0.99 deg (a square hole holds a peg whose tip is on its axis h deep within c / h
    along each wall's normal: tilt <= atan(sqrt(2) c / h) = 1.4 deg at 29 mm); peak 15.3 N (bound v_max / k_P =
    20 N) and 0.15 N m; over the last second 30.1 mm deep, |f_z - 10| <= 0.44 N, moments <= 0.10 N m (f_z r),
    lateral forces <= 0.13 N, tilt <= 0.027 deg (3.00 deg at the start); the tip's x, y on the axis within
    0.3 um throughout."""
    history = insert(graph, 500)
    t, tip, tilt, force, moment = history[:, 0], history[:, 1:4], history[:, 4], history[:, 5:8], history[:, 8:11]
    touching = np.nan_to_num(np.linalg.norm(force, axis=1)) > 0.0
    first = int(np.argmax(touching))
    bottomed = int(np.argmax(np.nan_to_num(force[:, 2]) > PRESS / 2))  # the walls' friction stays below 2 N
    assert RIM - tip[first, 2] == pytest.approx(0.0108, abs=0.5e-3), "the first wall contact's depth"
    walls = slice(first, bottomed)
    assert np.nanmax(np.abs(force[walls])) < 7.5 and np.nanmax(np.abs(moment[walls, :2])) < 0.08
    assert t[bottomed] == pytest.approx(3.5, abs=0.15), "35 mm at v_max = 1 cm/s"
    assert tilt[bottomed] < np.degrees(np.arctan(np.sqrt(2.0) * (HOLE_HALF_WIDTH - PEG_RADIUS) / 0.029))
    assert np.nanmax(np.linalg.norm(force, axis=1)) < 20.0 and np.nanmax(np.abs(moment[:, :2])) < 0.2
    rest = slice(-100, None)
    assert RIM - tip[rest, 2] == pytest.approx(RIM - BOTTOM + PRESS / STIFFNESS, abs=0.02e-3), "30.1 mm deep"
    assert np.nanmax(np.abs(force[rest, 2] - PRESS)) < 1.0
    assert np.nanmax(np.abs(force[rest, :2])) < 0.5 and np.nanmax(np.abs(moment[rest, :2])) < 0.15
    assert tilt[rest].max() < 0.1
    np.testing.assert_allclose(tip[:, :2], np.broadcast_to(HOLE_AXIS, (len(t), 2)), atol=1e-6)


def test_position_control_of_the_same_insertion_pushes_the_tilted_peg_into_the_walls(graph):
    """force_control none, the reference going down to the bottom in 3.5 s (waypoints_publisher) at 3 deg:
    what the springs give for the geometry's overlaps. Measured (load ~8): the -y wall first felt 11.0 mm deep;
    at the bottom -28.9, 86.9, 57.0 N (geometry: -28.6, 86.6, 56.9 N) and -3.10, -1.15 N m about the tip
    (geometry: -3.05, -1.12 N m, the walls' forces 30 mm above the tip and the bottom's r from it, on the side
    the peg leans to); the tilt stays 3.0 deg."""
    history = insert(graph, 400, force_control="none")
    tip, tilt, force, moment = history[:, 1:4], history[:, 4], history[:, 5:8], history[:, 8:11]
    rest = slice(-30, None)
    depth = RIM - BOTTOM
    assert RIM - tip[rest, 2] == pytest.approx(depth, abs=1e-6)
    theta = np.radians(tilt[-1])
    # the side leans towards (sin 30, -cos 30) deg: per metre above the tip, tan(theta) times those along x, y;
    # the horizontal section, an ellipse of semi-axes r / cos(theta) (along the lean) and r, reaches beyond r
    lean = np.tan(theta) * TILT_AXIS[[1, 0]]
    beyond = PEG_RADIUS * np.sqrt(1.0 + np.tan(theta) ** 2 * TILT_AXIS[[1, 0]] ** 2)
    pushed = STIFFNESS * (depth * lean + beyond - HOLE_HALF_WIDTH)  # [N] by the +x and the -y wall
    on_bottom = STIFFNESS * PEG_RADIUS * np.sin(theta)  # the end face's low edge, r sin(theta) deep
    expected_force = [-pushed[0], pushed[1], on_bottom + (pushed * lean).sum()]  # the walls' normals tilt by lean
    expected_moment = -(depth * pushed[[1, 0]] + PEG_RADIUS * np.cos(theta) * on_bottom * TILT_AXIS[:2])
    np.testing.assert_allclose(force[rest], np.broadcast_to(expected_force, (30, 3)), rtol=0.05)
    np.testing.assert_allclose(moment[rest, :2], np.broadcast_to(expected_moment, (30, 2)), rtol=0.05)
    assert np.all(np.abs(tilt - 3.0) < 0.05)
