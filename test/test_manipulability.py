"""Yoshikawa's measure and the velocity ellipsoid (notes 001) against closed forms, numpy's SVD and invariances."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from control_core.model.manipulability import (
    JacobianShapeError,
    frame_manipulability,
    velocity_ellipsoid,
    yoshikawa,
)
from control_core.model.robot_model import Kinematics, RobotModel

angles = st.floats(min_value=-np.pi, max_value=np.pi, allow_nan=False)


@pytest.fixture(scope="module")
def two_link() -> tuple[RobotModel, Kinematics]:
    robot = RobotModel.shipped("two_link_planar")
    return robot, Kinematics(robot)


@pytest.fixture(scope="module")
def kr5() -> tuple[RobotModel, Kinematics]:
    robot = RobotModel.shipped("kuka_kr5")
    return robot, Kinematics(robot)


def planar_position_jacobian(two_link, theta_1: float, theta_2: float) -> np.ndarray:
    """The arm's plane is the world's x-z plane (the URDF stands the notes' plane upright), so the
    planar position Jacobian is J_v's x and z rows (its y row is zero)."""
    robot, kinematics = two_link
    kinematics.update(np.array([theta_1, theta_2]))
    jacobian = kinematics.jacobian(robot.frame_id("tip"))
    assert np.abs(jacobian[1]).max() < 1e-15, "the tip moves out of the x-z plane"
    return jacobian[[0, 2]]


@settings(max_examples=200, deadline=None)
@given(theta_1=angles, theta_2=angles)
def test_two_link_planar_measure_is_l1_l2_abs_sin_theta_2(two_link, theta_1, theta_2):
    """w = l1 l2 |sin theta_2| with l1 = l2 = 1 m, whatever theta_1."""
    w = yoshikawa(planar_position_jacobian(two_link, theta_1, theta_2))
    assert w == pytest.approx(abs(np.sin(theta_2)), abs=1e-12), f"w = {w}, l1 l2 |sin theta_2| = {abs(np.sin(theta_2))}"


@pytest.mark.parametrize("theta_2", [0.0, np.pi, -np.pi], ids=["stretched", "folded", "folded_negative"])
def test_measure_is_zero_at_the_two_link_singularities(two_link, theta_2):
    jacobian = planar_position_jacobian(two_link, 0.7, theta_2)
    assert yoshikawa(jacobian) < 1e-15
    ellipsoid = velocity_ellipsoid(jacobian)
    assert ellipsoid.semi_axes[-1] < 1e-15, "a singular arm's ellipsoid should be flat"
    assert ellipsoid.condition_number > 1e15
    assert ellipsoid.semi_axes[0] > 0.5, "stretched or folded, the tip still moves along one direction"


def test_kr5_full_jacobian_measure_is_zero_at_the_wrist_singularity_and_not_beside_it(kr5):
    """q5 = 0 aligns joints 4 and 6 (UAIBot's q0 is such a configuration); q5 = 0.3 does not."""
    robot, kinematics = kr5
    tool = robot.frame_id("tool0")
    kinematics.update(robot.initial_positions)
    assert robot.initial_positions[4] == 0.0
    singular = frame_manipulability(kinematics, tool, part="full")
    assert singular.measure < 1e-15, f"w(J) at q5 = 0 is {singular.measure}"
    q = robot.initial_positions.copy()
    q[4] = 0.3
    kinematics.update(q)
    beside = frame_manipulability(kinematics, tool, part="full")
    assert beside.measure > 1e-3, f"w(J) at q5 = 0.3 is {beside.measure}"
    # the position part is not singular at q5 = 0: the wrist singularity loses a rotation
    kinematics.update(robot.initial_positions)
    assert frame_manipulability(kinematics, tool).measure > 1e-2


def test_measure_equals_sqrt_det_J_JT_where_well_conditioned():
    rng = np.random.default_rng(7)
    for shape in [(1, 4), (2, 2), (3, 6), (6, 6), (4, 7)]:
        jacobian = rng.normal(size=shape)
        assert yoshikawa(jacobian) == pytest.approx(np.sqrt(np.linalg.det(jacobian @ jacobian.T)), rel=1e-10)


@pytest.mark.parametrize("shape", [(2, 2), (3, 6), (6, 6), (4, 7)])
def test_ellipsoid_axes_and_directions_are_numpys_svd(shape):
    rng = np.random.default_rng(sum(shape))
    jacobian = rng.normal(size=shape)
    ellipsoid = velocity_ellipsoid(jacobian)
    u, sigma, _ = np.linalg.svd(jacobian)
    np.testing.assert_allclose(ellipsoid.semi_axes, sigma, rtol=1e-12)
    # each direction is numpy's u_i up to the sign the SVD leaves free
    alignment = np.abs(np.sum(ellipsoid.directions * u, axis=0))
    np.testing.assert_allclose(alignment, 1.0, atol=1e-12, err_msg="directions are not numpy's u_i up to sign")
    np.testing.assert_allclose(ellipsoid.directions.T @ ellipsoid.directions, np.eye(shape[0]), atol=1e-12)
    # the notes' ellipsoid: J J^T = U S^2 U^T, and every unit joint speed lands inside it,
    # on it when it is in J's row space
    np.testing.assert_allclose(
        ellipsoid.directions @ np.diag(ellipsoid.semi_axes**2) @ ellipsoid.directions.T,
        jacobian @ jacobian.T,
        atol=1e-12,
    )
    inverse = np.linalg.inv(jacobian @ jacobian.T)
    for _ in range(20):
        qdot = rng.normal(size=shape[1])
        qdot /= np.linalg.norm(qdot)
        v = jacobian @ qdot
        assert v @ inverse @ v <= 1.0 + 1e-12
        in_row_space = np.linalg.pinv(jacobian) @ (jacobian @ qdot)
        v = jacobian @ (in_row_space / np.linalg.norm(in_row_space))
        assert v @ inverse @ v == pytest.approx(1.0, abs=1e-10)
    assert ellipsoid.volume_measure == pytest.approx(yoshikawa(jacobian), rel=1e-12)


def test_ellipsoid_directions_have_a_fixed_sign_so_monitoring_does_not_flicker():
    jacobian = np.random.default_rng(3).normal(size=(3, 6))
    ellipsoid = velocity_ellipsoid(jacobian)
    largest = ellipsoid.directions[np.argmax(np.abs(ellipsoid.directions), axis=0), np.arange(3)]
    assert np.all(largest > 0.0)
    np.testing.assert_array_equal(velocity_ellipsoid(jacobian.copy()).directions, ellipsoid.directions)


def random_rotation(rng: np.random.Generator, size: int) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(size, size)))
    return q * np.sign(np.diag(r))


def test_measure_is_invariant_to_world_rotations_and_joint_space_rotations_and_scales_as_c_to_the_m():
    """w(R J Q) = w(J) for orthogonal R (m x m), Q (n x n); w(c J) = |c|^m w(J); the ellipsoid of
    R J has the same axes, turned by R."""
    rng = np.random.default_rng(11)
    for m, n in [(2, 2), (3, 6), (6, 6), (3, 7)]:
        jacobian = rng.normal(size=(m, n))
        rotation, joint_rotation = random_rotation(rng, m), random_rotation(rng, n)
        w = yoshikawa(jacobian)
        assert yoshikawa(rotation @ jacobian @ joint_rotation) == pytest.approx(w, rel=1e-10)
        assert yoshikawa(-2.5 * jacobian) == pytest.approx(2.5**m * w, rel=1e-10)
        turned, original = velocity_ellipsoid(rotation @ jacobian), velocity_ellipsoid(jacobian)
        np.testing.assert_allclose(turned.semi_axes, original.semi_axes, rtol=1e-10)
        alignment = np.abs(np.sum(turned.directions * (rotation @ original.directions), axis=0))
        np.testing.assert_allclose(alignment, 1.0, atol=1e-9)


def test_kr5_measure_does_not_depend_on_the_first_joint(kr5):
    """Turning the whole arm about the vertical axis 1 rotates J_v by the same rotation: w is unchanged."""
    robot, kinematics = kr5
    tool = robot.frame_id("tool0")
    q = np.array([0.0, -1.2, -0.6, 0.5, 0.8, 0.3])
    values = []
    for q1 in np.linspace(-2.5, 2.5, 7):
        q[0] = q1
        kinematics.update(q)
        values.append(frame_manipulability(kinematics, tool).measure)
    np.testing.assert_allclose(values, values[0], rtol=1e-10)


def test_frame_helper_uses_the_linear_part_by_default(kr5):
    robot, kinematics = kr5
    tool = robot.frame_id("tool0")
    kinematics.update(np.array([0.4, -1.2, -0.6, 0.5, 0.8, 0.3]))
    jacobian = kinematics.jacobian(tool)
    assert frame_manipulability(kinematics, tool).measure == pytest.approx(yoshikawa(jacobian[:3]), rel=1e-14)
    assert frame_manipulability(kinematics, tool, "angular").measure == pytest.approx(yoshikawa(jacobian[3:]))
    assert frame_manipulability(kinematics, tool, "full").ellipsoid.semi_axes.shape == (6,)
    with pytest.raises(ValueError, match="part must be one of"):
        frame_manipulability(kinematics, tool, "twist")


@pytest.mark.parametrize(
    ("jacobian", "message"),
    [
        (np.zeros((3, 2)), "more task rows than joints"),
        (np.zeros(3), "2-D"),
        (np.zeros((0, 3)), "1 <= m <= n"),
        (np.full((2, 3), np.nan), "non-finite"),
    ],
    ids=["more_rows_than_joints", "vector", "empty", "nan"],
)
def test_measure_refuses_jacobians_it_is_not_defined_for(jacobian, message):
    with pytest.raises(JacobianShapeError, match=message):
        yoshikawa(jacobian)
    with pytest.raises(JacobianShapeError, match=message):
        velocity_ellipsoid(jacobian)


def test_force_ellipsoid_has_the_velocity_axes_and_inverse_semi_axes_of_numpys_svd(kr5):
    """gamma^T (J J^T) gamma = 1: semi-axes 1 / sigma_i of numpy's SVD along its u_i, each end point on
    the quadric, and the torque that balances it, tau = J^T gamma, of unit norm."""
    robot, kinematics = kr5
    tool = robot.frame_id("tool0")
    kinematics.update(np.array([0.4, -1.2, -0.6, 0.5, 0.8, 0.3]))
    jacobian = kinematics.jacobian(tool)[:3]
    ellipsoid = frame_manipulability(kinematics, tool).ellipsoid
    u, sigma, _ = np.linalg.svd(jacobian)
    np.testing.assert_allclose(ellipsoid.force_semi_axes, 1.0 / sigma, rtol=1e-12)
    for axis, length in zip(ellipsoid.directions.T, ellipsoid.force_semi_axes, strict=True):
        gamma = length * axis
        assert gamma @ jacobian @ jacobian.T @ gamma == pytest.approx(1.0, rel=1e-12)
        assert np.linalg.norm(jacobian.T @ gamma) == pytest.approx(1.0, rel=1e-12)
    np.testing.assert_allclose(np.abs(ellipsoid.directions.T @ u), np.eye(3), atol=1e-12)


def test_force_ellipsoid_is_unbounded_along_a_singular_direction():
    ellipsoid = velocity_ellipsoid(np.array([[1.0, 0.0], [0.0, 0.0]]))
    assert ellipsoid.force_semi_axes[0] == 1.0 and ellipsoid.force_semi_axes[1] == np.inf
