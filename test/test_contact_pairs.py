"""The contact model (its broad phase anchored by every pair's signed distance, then only the pairs
it cannot rule out, float arithmetic per contact) against coal's full pair loop: every pair tested
and measured, the module docstring's formulas in numpy at the joint's origin (LOCAL_WORLD_ALIGNED),
at many configurations of a press and a slide on kr5_table."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from control_core.model.robot_model import RobotModel
from control_core.simulation.contact import DEFAULT_SLIP_VELOCITY, ContactModel, ExternalWrench
from control_core.world.description import shipped_world

#: tool0 pointing down over kr5_table's table, the probe ball 1 mm into the top (benchmarks.sim_step).
PRESS = np.array([1.2228, -1.1698, 0.2989, 0.0021, 0.8709, 1.2241])


def below(model: pin.Model, frame: int, sensor: int) -> bool:
    """Whether `frame` is the sensor's or one of its descendants in the frame tree."""
    path = [frame]
    while path[-1] != 0:
        path.append(model.frames[path[-1]].parentFrame)
    return sensor in path


def full_pair_loop(contact: ContactModel, q: np.ndarray, qd: np.ndarray, push: ExternalWrench | None):
    """(contacts as (geometry, object, p, n, d, f), tau, sensor wrench) by every pair of coal."""
    robot, world = contact.robot, contact.world
    model, data = robot.model, robot.model.createData()
    geometry_model = contact.geometry_model
    geometry_data = pin.GeometryData(geometry_model)
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    pin.updateGeometryPlacements(model, data, geometry_model, geometry_data)
    objects = {item.name: item.contact for item in world.objects}
    sensor = data.oMf[contact.sensor]
    torques, force_sum, torque_sum, found = np.zeros(model.nv), np.zeros(3), np.zeros(3), []
    for index, pair in enumerate(geometry_model.collisionPairs):
        body = geometry_model.geometryObjects[pair.first]
        name = geometry_model.geometryObjects[pair.second].name.split("/", 1)[1]
        if not pin.computeCollision(geometry_model, geometry_data, index):
            continue
        result = pin.computeDistance(geometry_model, geometry_data, index)
        if result.min_distance >= 0.0:
            continue
        k, c, mu = objects[name].stiffness, objects[name].damping, objects[name].friction
        n = -np.asarray(result.normal)
        p = 0.5 * (np.asarray(result.getNearestPoint1()) + np.asarray(result.getNearestPoint2()))
        origin = data.oMi[body.parentJoint].translation
        jacobian = pin.getJointJacobian(model, data, body.parentJoint, pin.LOCAL_WORLD_ALIGNED)
        twist = jacobian @ qd
        v = twist[:3] + np.cross(twist[3:], p - origin)
        depth, rate = -result.min_distance, -(n @ v)
        f_n = max(0.0, k * depth + c * rate)
        slip = v - (n @ v) * n
        speed = np.linalg.norm(slip)
        f = f_n * n - (mu * f_n * np.tanh(speed / DEFAULT_SLIP_VELOCITY) / speed * slip if speed > 0 else 0.0)
        torques += jacobian.T @ np.concatenate([f, np.cross(p - origin, f)])
        found.append((body.name, name, p, n, depth, f))
        if below(model, body.parentFrame, contact.sensor):  # the sensor feels the bodies beyond it
            force_sum += f
            torque_sum += np.cross(p - sensor.translation, f)
    if push is not None:
        rotation = data.oMf[push.frame].rotation
        f, m = rotation @ push.force, rotation @ push.torque
        jacobian = pin.getFrameJacobian(model, data, contact.end_effector, pin.LOCAL_WORLD_ALIGNED)
        torques += jacobian.T @ np.concatenate([f, m])
        force_sum += f
        torque_sum += m + np.cross(data.oMf[contact.end_effector].translation - sensor.translation, f)
    wrench = np.concatenate([sensor.rotation.T @ force_sum, sensor.rotation.T @ torque_sum])
    return found, torques, wrench


def test_the_contact_model_equals_coals_full_pair_loop():
    robot = RobotModel.shipped("kuka_kr5")
    world = shipped_world("kr5_table")
    rng = np.random.default_rng(12)
    touching = clear = 0
    for sample in range(400):
        # around the press (in and out of the table, sliding) and across the workspace
        spread = 0.01 if sample % 2 else 0.6
        q = PRESS + rng.normal(scale=spread, size=6)
        qd = rng.normal(scale=0.3, size=6)
        push = None
        if sample % 5 == 0:
            push = ExternalWrench(robot.frame_id("base_link"), rng.normal(size=3) * 20, rng.normal(size=3))
        # a new model each time: coal's GJK/EPA start from the previous call's guess, and on a face
        # lying on the table the witness points are not unique (each history picks its own)
        contact = ContactModel(robot, world, "tool0", "tool0")
        interaction = contact.evaluate(q, qd, push)
        found, torques, wrench = full_pair_loop(contact, q, qd, push)
        assert [(c.robot_geometry, c.world_object) for c in interaction.contacts] == [f[:2] for f in found]
        for point, (_, _, p, n, depth, f) in zip(interaction.contacts, found, strict=True):
            assert np.allclose(point.point, p, rtol=0, atol=1e-15) and np.allclose(point.normal, n, rtol=0, atol=1e-15)
            assert abs(point.depth - depth) <= 1e-15
            assert np.allclose(point.force, f, rtol=1e-12, atol=1e-12)
        assert np.allclose(interaction.joint_torques, torques, rtol=1e-12, atol=1e-12)
        assert np.allclose(interaction.sensor_wrench, wrench, rtol=1e-12, atol=1e-12)
        touching += bool(found)
        clear += not found
    assert touching > 50 and clear > 50, (touching, clear)  # both paths ran
