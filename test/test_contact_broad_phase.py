"""The contact model's broad phase (control_core.simulation.contact, "Which pairs to test") against
coal on every pair: anchored at q_0, it never leaves out a pair that coal finds overlapping at q,
for revolute arms, prismatic slides and a prismatic joint after a revolute one (the lever that
grows), at random q_0 and q; and the sub-steps' tau_env equals the every-pair evaluation."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from control_core.model.robot_model import RobotModel
from control_core.simulation.contact import ContactModel, ExternalWrench
from control_core.world.description import parse_world, shipped_world

KR5 = RobotModel.shipped("kuka_kr5")
#: tool0 pointing down over kr5_table's table, the probe ball 1 mm into the top (benchmarks.sim_step).
PRESS = np.array([1.2228, -1.1698, 0.2989, 0.0021, 0.8709, 1.2241])


def _box(name: str, size: list[float], xyz: list[float]) -> dict:
    return {"name": name, "shape": "box", "size": size, "pose": {"xyz": xyz}}


#: A boom swinging about z with a slide along it: the slide's |q| lengthens the swing's lever.
TELESCOPE_URDF = """<robot name="telescope">
  <link name="base_link"/>
  <link name="boom">
    <collision><origin xyz="0.3 0 0"/><geometry><box size="0.6 0.08 0.08"/></geometry></collision></link>
  <link name="slider"><collision><origin xyz="0.1 0 0"/><geometry><sphere radius="0.06"/></geometry></collision></link>
  <link name="tip"><collision><geometry><cylinder radius="0.03" length="0.2"/></geometry></collision></link>
  <joint name="swing" type="revolute"><parent link="base_link"/><child link="boom"/><origin xyz="0 0 0.2"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" velocity="2" effort="100"/></joint>
  <joint name="extend" type="prismatic"><parent link="boom"/><child link="slider"/><origin xyz="0.2 0 0"/>
    <axis xyz="1 0 0"/><limit lower="0" upper="0.8" velocity="1" effort="100"/></joint>
  <joint name="nod" type="revolute"><parent link="slider"/><child link="tip"/><origin xyz="0.2 0 0"/>
    <axis xyz="0 1 0"/><limit lower="-1.5" upper="1.5" velocity="2" effort="100"/></joint>
</robot>"""
TELESCOPE_WORLD = parse_world(
    {
        "objects": [
            _box("post", [0.1, 0.1, 0.6], [0.7, 0.3, 0.2]),
            _box("wall", [0.05, 2.0, 1.0], [-0.9, 0.0, 0.3]),
            {"name": "ball", "shape": "sphere", "radius": 0.1, "pose": {"xyz": [0.3, -0.6, 0.25]}},
            {"name": "floor", "shape": "plane", "pose": {"xyz": [0.0, 0.0, 0.11]}},
        ]
    }
)
#: A ball on three slides (test_contact_ball's robot) over a floor and by a box.
SLIDES_URDF = """<robot name="slides">
  <link name="base_link"/><link name="carriage_x"/><link name="carriage_y"/>
  <link name="ball"><collision><geometry><sphere radius="0.05"/></geometry></collision></link>
  <joint name="x" type="prismatic"><parent link="base_link"/><child link="carriage_x"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" velocity="1" effort="100"/></joint>
  <joint name="y" type="prismatic"><parent link="carriage_x"/><child link="carriage_y"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" velocity="1" effort="100"/></joint>
  <joint name="z" type="prismatic"><parent link="carriage_y"/><child link="ball"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" velocity="1" effort="100"/></joint>
</robot>"""
SLIDES_WORLD = parse_world(
    {"objects": [{"name": "floor", "shape": "plane"}, _box("block", [0.2, 0.2, 0.2], [0.3, 0, 0.1])]}
)

CASES = {
    # (robot, world, end effector, anchors around, their spread [rad or m], the motion's scales)
    "kr5 over the table": (KR5, shipped_world("kr5_table"), "tool0", PRESS, 0.4, (0.003, 0.03, 0.3)),
    "telescope": (
        RobotModel(TELESCOPE_URDF),
        TELESCOPE_WORLD,
        "tip",
        np.array([0.0, 0.4, 0.0]),
        1.0,
        (0.003, 0.03, 0.3),
    ),
    "slides": (RobotModel(SLIDES_URDF), SLIDES_WORLD, "ball", np.array([0.2, 0.0, 0.1]), 0.15, (0.003, 0.03, 0.1)),
}


def overlapping(contact: ContactModel, q: np.ndarray) -> set[int]:
    """The pairs whose signed distance at q coal gives as negative, on geometry data of their own."""
    model, data = contact.robot.model, contact.robot.model.createData()
    geometry_data = pin.GeometryData(contact.geometry_model)
    pin.forwardKinematics(model, data, q)
    pin.updateGeometryPlacements(model, data, contact.geometry_model, geometry_data)
    pairs = range(len(contact.geometry_model.collisionPairs))
    return {i for i in pairs if pin.computeDistance(contact.geometry_model, geometry_data, i).min_distance < 0.0}


@pytest.mark.parametrize("case", CASES)
def test_the_broad_phase_never_leaves_out_a_pair_coal_finds_overlapping(case: str) -> None:
    robot, world, end_effector, centre, spread, scales = CASES[case]
    rng = np.random.default_rng(2026)
    contact = ContactModel(robot, world, end_effector)
    every = len(contact.geometry_model.collisionPairs)
    reached = skipped = 0
    for _ in range(60):
        q0 = np.clip(centre + rng.uniform(-spread, spread, robot.nq), robot.lower, robot.upper)
        contact = ContactModel(robot, world, end_effector)  # a new anchor: its first evaluate measures every pair
        contact.evaluate(q0, np.zeros(robot.nq))
        before = overlapping(contact, q0)
        for scale in scales:
            q = q0 + scale * rng.standard_normal(robot.nq)
            found, kept = overlapping(contact, q), set(contact.candidates(q))
            assert found <= kept, f"{case}, q0 {q0.tolist()}, q {q.tolist()}: left out {sorted(found - kept)}"
            reached += bool(found - before)  # pairs that came into contact since the anchor
            skipped += len(kept) < every
    # both sides of the bound ran: pairs reached during the motion, and pairs left out
    assert reached >= 5 and skipped >= 40, (reached, skipped)


def test_the_sub_step_torques_equal_the_every_pair_evaluation() -> None:
    """joint_torques after an anchor against a new model's evaluate at the same state (every pair
    measured), around the press: the probe ball's contact (one witness point, so coal's history
    does not move it) coming and going, with and without a push."""
    rng = np.random.default_rng(12)
    world = shipped_world("kr5_table")
    pushes = [None, ExternalWrench(KR5.frame_id("base_link"), np.array([3.0, -2.0, -10.0]), np.array([0.1, 0, 0]))]
    touching = idle = 0
    for sample in range(60):
        q0 = PRESS + rng.normal(scale=2e-3, size=6)
        q, qd = q0 + rng.normal(scale=1e-3, size=6), rng.normal(scale=0.2, size=6)
        push = pushes[sample % 2]
        anchored = ContactModel(KR5, world, "tool0", "tool0")
        anchored.evaluate(q0, qd, push)
        torques = anchored.joint_torques(q, qd, push)
        reference = ContactModel(KR5, world, "tool0", "tool0").evaluate(q, qd, push)
        if push is None and not reference.contacts:
            assert torques is None
            idle += 1
            continue
        touching += bool(reference.contacts)
        np.testing.assert_allclose(torques, reference.joint_torques, rtol=1e-12, atol=1e-12)
    assert touching > 15 and idle > 5, (touching, idle)
