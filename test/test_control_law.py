"""Scalar control functions, the damped pseudoinverse and the control law's signs."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from control_core.control.control_functions import LinearControl, SaturatedLinearControl
from control_core.control.control_law import KinematicControlLaw, damped_pinv_solve
from control_core.model.robot_model import Kinematics, RobotModel
from control_core.references.pose_reference import PoseReference
from control_core.tasks import PoseTask

finite = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False)
CONTROL_FUNCTIONS = [LinearControl(2.0), LinearControl(np.array([1.0, 3.0])), SaturatedLinearControl(0.25, 0.01)]


@pytest.mark.parametrize("control_function", CONTROL_FUNCTIONS, ids=repr)
@given(w=finite)
def test_control_functions_are_scalar_control_functions(control_function, w):
    """f(0) = 0, f(w) < 0 for w > 0, f(w) > 0 for w < 0, per component."""
    value = control_function(np.array([w, w]))
    assert np.all(np.sign(value) == -np.sign(w))
    assert np.all(control_function(np.zeros(2)) == 0.0)


def test_saturated_function_is_the_notes_piecewise_function():
    f = SaturatedLinearControl(0.5, 0.1)
    w = np.array([-1.0, -0.1, -0.05, 0.0, 0.05, 0.1, 1.0])
    np.testing.assert_allclose(f(w), [0.5, 0.5, 0.25, 0.0, -0.25, -0.5, -0.5])
    per_component = SaturatedLinearControl(np.array([1.0, 2.0]), np.array([0.1, 0.2]))
    np.testing.assert_allclose(per_component(np.array([0.05, 0.05])), [-0.5, -0.5])


def test_saturated_function_converges_faster_than_linear_from_the_notes_start():
    """The notes' illustration: r' = f(r) from r = 1, f_1 = -r against f_2 saturated (A = 0.5, w_tol = 0.1)."""
    dt, linear, saturated = 1e-3, 1.0, 1.0
    linear_f, saturated_f = LinearControl(1.0), SaturatedLinearControl(0.5, 0.1)
    time_to_tolerance = {}
    for k in range(20_000):
        linear += dt * float(linear_f(np.array([linear]))[0])
        saturated += dt * float(saturated_f(np.array([saturated]))[0])
        for name, value in (("linear", linear), ("saturated", saturated)):
            if abs(value) < 1e-3 and name not in time_to_tolerance:
                time_to_tolerance[name] = k * dt
    assert time_to_tolerance["saturated"] < time_to_tolerance["linear"], time_to_tolerance


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf")])
def test_control_functions_refuse_non_positive_parameters(bad):
    with pytest.raises(ValueError, match="gain"):
        LinearControl(bad)
    with pytest.raises(ValueError, match="tolerance"):
        SaturatedLinearControl(0.25, bad)


@pytest.mark.parametrize("shape", [(6, 6), (4, 6), (6, 3), (3, 7)])
def test_damped_pseudoinverse_equals_uaibots_formula(shape):
    rng = np.random.default_rng(1)
    matrix, b = rng.normal(size=shape), rng.normal(size=shape[0])
    eps = 1e-3
    uaibot_dp_inv = np.linalg.inv(matrix.T @ matrix + eps * np.eye(shape[1])) @ matrix.T
    np.testing.assert_allclose(damped_pinv_solve(matrix, b, eps), uaibot_dp_inv @ b, rtol=1e-9, atol=1e-12)


def test_damped_solution_stays_bounded_at_a_singular_matrix():
    """rank 1: the undamped inverse does not exist, the damped one is finite and ~ the pseudoinverse."""
    matrix = np.outer([1.0, 2.0], [1.0, -1.0, 0.5])
    solution = damped_pinv_solve(matrix, np.array([1.0, 2.0]), 1e-9)
    np.testing.assert_allclose(solution, np.linalg.pinv(matrix) @ [1.0, 2.0], atol=1e-6)


def test_control_law_makes_the_task_fall_at_the_rate_F_asks():
    """Away from singularities J_r u = F(r) - dr/dt, so dr/dt along u equals F(r) - small damping error."""
    robot = RobotModel.shipped("kuka_kr5")
    kinematics = Kinematics(robot)
    q = robot.initial_positions + 0.3
    kinematics.update(q)
    start = kinematics.pose(robot.frame_id("tool0"))
    target = PoseReference(start.position + [0.01, -0.02, 0.01], start.rotation)
    law = KinematicControlLaw(PoseTask(robot, "tool0"), LinearControl(2.0), damping=1e-9)
    step = law.compute(kinematics, target)
    evaluation = law.task.evaluate(kinematics, target)
    np.testing.assert_allclose(evaluation.jacobian @ step.command, -2.0 * evaluation.value, atol=1e-7)
    with pytest.raises(ValueError, match="damping"):
        KinematicControlLaw(law.task, law.control_function, damping=0.0)
