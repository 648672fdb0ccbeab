"""A secondary objective in the main task's null space: exact projection, the task's error history
against the single-task run, and each objective's improvement (KR5, position tasks: the full pose
of a six-joint arm has no null space)."""

from __future__ import annotations

import numpy as np
import pytest

from control_core.closed_loop import ClosedLoopRun, run_closed_loop
from control_core.control.control_functions import LinearControl
from control_core.control.control_law import KinematicControlLaw, damped_pinv_solve
from control_core.control.priorities import (
    JointCentring,
    LimitDistance,
    Manipulability,
    PrioritizedControlLaw,
    SecondaryObjective,
    row_space_basis,
)
from control_core.control.singularity import AdaptiveDamping, AdaptiveDampingLaw
from control_core.model.robot_model import Kinematics, RobotModel
from control_core.references.pose_reference import PoseReference
from control_core.references.trajectories import offset_pose
from control_core.simulation.simulator import SimulatedRobot
from control_core.tasks import PoseTask

DT, EPS, GAIN = 0.01, 1e-3, 2.0
#: Near the elbow singularity (q3 = -1.5: sigma_min(J_v) = 0.041, w = 0.0032), wrist off centre.
START = np.array([1.57, -1.57, -1.5, 1.2, 0.9, 2.0])
#: UAIBot's q0 with the wrist off centre, away from singularities of J_v.
REACH_START = np.array([1.57, -1.57, 0.0, 1.2, 0.9, 2.0])
EXAMPLE_1_OFFSET = [-0.3, 0.2, -0.3]


@pytest.fixture(scope="module")
def kr5() -> RobotModel:
    return RobotModel.shipped("kuka_kr5")


def objectives(robot: RobotModel) -> dict[str, SecondaryObjective]:
    return {
        "centring": JointCentring(robot, 0.4),
        "limits": LimitDistance(robot, 0.2),
        "manipulability": Manipulability(robot, "tool0", 10.0),
    }


def position_task(robot: RobotModel, aligned_axes: str = "") -> PoseTask:
    return PoseTask(robot, "tool0", aligned_axes=aligned_axes)


def run(
    robot: RobotModel,
    law: KinematicControlLaw,
    start: np.ndarray,
    offset: list[float],
    seconds: float = 6.0,
    dt: float = DT,
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> ClosedLoopRun:
    """The core loop on the KR5 (limits enforced) towards the start pose moved by `offset` [m]
    and turned by `rpy` [rad]."""
    kinematics = Kinematics(robot)
    kinematics.update(start)
    target = offset_pose(kinematics.pose(robot.frame_id("tool0")), offset, list(rpy))
    return run_closed_loop(law, SimulatedRobot(robot, dt, start), target.sample, round(seconds / dt))


def measures(robot: RobotModel, objective: SecondaryObjective, positions: np.ndarray) -> np.ndarray:
    kinematics = Kinematics(robot)
    values = []
    for q in positions:
        kinematics.update(q)
        values.append(objective.measure(kinematics))
    return np.array(values)


def task_deviation(single: ClosedLoopRun, prioritized: ClosedLoopRun) -> float:
    """max over steps and components of |r_prioritized - r_single|."""
    return float(np.abs(prioritized.task_values - single.task_values).max())


# The projection ---------------------------------------------------------------------------


class Recorder:
    """Runs a prioritized law and checks, at every cycle's q, what the projection did."""

    def __init__(self, law: PrioritizedControlLaw) -> None:
        self.law = law
        self.single = KinematicControlLaw(law.task, law.control_function, law.damping)
        self.leaks: list[float] = []
        self.main_equal: list[bool] = []

    def compute(self, kinematics: Kinematics, reference: PoseReference):
        step = self.law.compute(kinematics, reference)
        jacobian = self.law.task.evaluate(kinematics, reference).jacobian
        terms = self.law.last
        scale = np.linalg.norm(jacobian, 2) * max(np.linalg.norm(terms.secondary), 1e-300)
        self.leaks.append(float(np.linalg.norm(jacobian @ terms.projected) / scale))
        self.main_equal.append(np.array_equal(terms.main, self.single.compute(kinematics, reference).command))
        return step


@pytest.mark.parametrize("aligned_axes", ["", "z"], ids=["position", "position_and_axis"])
@pytest.mark.parametrize("name", ["centring", "limits", "manipulability"])
def test_projected_term_has_no_task_space_component_and_the_main_term_is_the_single_task_law(kr5, name, aligned_axes):
    """At every cycle's q: |J_r N u_0| <= 1e-14 |J_r| |u_0|, and the main term is KinematicControlLaw's
    command at that q, bit for bit; so J_r u equals the single-task law's J_r u at the same q."""
    law = PrioritizedControlLaw(position_task(kr5, aligned_axes), LinearControl(GAIN), objectives(kr5)[name], EPS)
    recorder = Recorder(law)
    run(kr5, recorder, REACH_START, EXAMPLE_1_OFFSET, seconds=3.0)
    assert max(recorder.leaks) <= 1e-14, f"|J_r N u_0| / (|J_r| |u_0|) reached {max(recorder.leaks):.3g}"
    assert all(recorder.main_equal), "the main term differs from the single-task law's command"
    assert law.last.null_space_dimension == 6 - law.task.dimension


def null_space_projector(matrix: np.ndarray, rank_tolerance: float | None = None) -> np.ndarray:
    """N = I - V_r V_r^T from the law's row-space basis: the projector PrioritizedControlLaw applies."""
    basis = row_space_basis(matrix, rank_tolerance)
    return np.eye(matrix.shape[1]) - basis @ basis.T


def test_damped_projector_would_leak_into_the_task_near_a_singularity(kr5):
    """N_eps = I - J^{+(eps)} J gives |J N_eps| = max_i sigma_i eps / (sigma_i^2 + eps): near the
    elbow singularity (sigma_min = 0.041, about sqrt(eps)) that is 0.015 of u_0, against 1e-16."""
    kinematics = Kinematics(kr5)
    kinematics.update(START)
    jacobian = kinematics.jacobian(kr5.frame_id("tool0"))[:3]
    sigma = np.linalg.svd(jacobian, compute_uv=False)
    damped_projector = np.eye(6) - np.column_stack([damped_pinv_solve(jacobian, column, EPS) for column in jacobian.T])
    damped_leak = np.linalg.norm(jacobian @ damped_projector, 2)
    assert damped_leak == pytest.approx(np.max(sigma * EPS / (sigma**2 + EPS)), rel=1e-6)
    assert damped_leak > 0.01, f"|J N_eps| = {damped_leak:.3g}"
    assert np.linalg.norm(jacobian @ null_space_projector(jacobian), 2) < 1e-15


def test_projector_is_exact_on_rank_deficient_matrices_and_drops_singular_values_below_the_tolerance():
    rank_two = np.outer([1.0, 2.0, 0.0], [1.0, 0.0, 1.0, 0.0]) + np.outer([0.0, 1.0, 1.0], [0.0, 1.0, 0.0, 1.0])
    projector = null_space_projector(rank_two)
    assert np.trace(projector) == pytest.approx(2.0)
    np.testing.assert_allclose(projector @ projector, projector, atol=1e-15)
    np.testing.assert_allclose(rank_two @ projector, 0.0, atol=1e-14)
    nearly = np.diag([1.0, 1e-9]) @ np.eye(2, 3)
    assert np.trace(null_space_projector(nearly)) == pytest.approx(1.0)  # 1e-9 counts: rank 2
    assert np.trace(null_space_projector(nearly, rank_tolerance=1e-6)) == pytest.approx(2.0)
    np.testing.assert_array_equal(null_space_projector(np.zeros((2, 3))), np.eye(3))


def test_full_pose_on_six_joints_has_no_null_space_so_the_command_is_the_single_task_laws(kr5):
    """The target is turned too: where the tool's axes equal the target's, the notes' axis rows
    1 - a_d^T a_e have zero Jacobian ((a_d x a_e)^T J_w), J_r drops to rank 3 and the projector
    would open those rotations to u_0 (see the next test)."""
    task = PoseTask(kr5, "tool0")
    law = PrioritizedControlLaw(task, LinearControl(GAIN), JointCentring(kr5, 1.0), EPS)
    turn = (0.3, -0.2, 0.4)
    single = run(kr5, KinematicControlLaw(task, LinearControl(GAIN), EPS), REACH_START, EXAMPLE_1_OFFSET, 2.0, rpy=turn)
    prioritized = run(kr5, law, REACH_START, EXAMPLE_1_OFFSET, 2.0, rpy=turn)
    assert law.last.null_space_dimension == 0
    assert task_deviation(single, prioritized) < 1e-12


def test_at_the_pose_tasks_goal_the_axis_rows_vanish_and_open_a_null_space(kr5):
    """Surprising but true: at r = 0 the full pose task's J_r has rank 3 (only the position rows),
    so the exact projector passes u_0 along rotations; the axis terms see it at second order."""
    kinematics = Kinematics(kr5)
    kinematics.update(REACH_START)
    pose = kinematics.pose(kr5.frame_id("tool0"))
    evaluation = PoseTask(kr5, "tool0").evaluate(kinematics, PoseReference(pose.position, pose.rotation))
    assert np.abs(evaluation.jacobian[3:]).max() < 1e-15
    law = PrioritizedControlLaw(PoseTask(kr5, "tool0"), LinearControl(GAIN), JointCentring(kr5, 1.0), EPS)
    law.compute(kinematics, PoseReference(pose.position, pose.rotation))
    assert law.last.null_space_dimension == 3


# The criterion ------------------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "change"),
    [("centring", -0.2), ("limits", -0.3), ("manipulability", +0.3)],
    ids=["centring", "limits", "manipulability"],
)
def test_holding_the_tool_position_the_error_equals_the_single_task_run_within_1e_6_while_the_measure_improves(
    kr5, name, change
):
    """Position task, reference = the start position, 6 s from START: the single-task run stays
    put (r = 0), the prioritized run reconfigures the arm in the null space. Measured at
    dt = 0.01 s: |r| <= 2.4e-7 (centring), 6.8e-7 (limits), 8.0e-7 (manipulability); the
    centring measure 0.369 -> 0.282 (-24 %), the limits' barrier above its minimum n = 6,
    H - 6, 0.921 -> 0.572 (-38 %), Yoshikawa's w of J_v 0.00323 -> 0.00428 (+33 %)."""
    objective = objectives(kr5)[name]
    task = position_task(kr5)
    single = run(kr5, KinematicControlLaw(task, LinearControl(GAIN), EPS), START, [0.0, 0.0, 0.0])
    prioritized = run(kr5, PrioritizedControlLaw(task, LinearControl(GAIN), objective, EPS), START, [0.0, 0.0, 0.0])
    deviation = task_deviation(single, prioritized)
    assert deviation <= 1e-6, f"the task's error differs from the single-task run by {deviation:.3g}"
    before, single_end = measures(kr5, objective, single.positions[[0, -1]])
    after = measures(kr5, objective, prioritized.positions[[-1]])[0]
    assert single_end == pytest.approx(before, abs=1e-12), "the single-task run should not move"
    floor = kr5.nq if name == "limits" else 0.0  # H >= n, reached at the centre
    relative = (after - floor) / (before - floor) - 1.0
    if change < 0:
        assert relative <= change, (
            f"{objective!r}: {before:.5f} -> {after:.5f} ({relative:+.1%}), expected <= {change:+.0%}"
        )
    else:
        assert relative >= change, (
            f"{objective!r}: {before:.5f} -> {after:.5f} ({relative:+.1%}), expected >= {change:+.0%}"
        )


def test_holding_the_tool_the_joints_move_away_from_the_limits(kr5):
    """LimitDistance raises the smallest normalized distance to a limit, 0.235 -> 0.298 of the range."""
    law = PrioritizedControlLaw(position_task(kr5), LinearControl(GAIN), LimitDistance(kr5, 0.2), EPS)
    positions = run(kr5, law, START, [0.0, 0.0, 0.0]).positions
    span = kr5.upper - kr5.lower
    distance = np.min(np.minimum(positions - kr5.lower, kr5.upper - positions) / span, axis=1)
    assert distance[0] == pytest.approx(0.2354, abs=1e-4)
    assert distance[-1] >= 0.29, f"the nearest limit is {distance[-1]:.4f} of its range away after 6 s"


#: Chiaverini's form of the robust damping: eps = 0 (J_r^+) wherever sigma_min >= 0.05.
EXACT_AWAY_FROM_SINGULARITIES = AdaptiveDamping(eps_0=0.0, sigma_threshold=0.05, eps_max=0.05)


@pytest.mark.parametrize(("name", "bound"), [("centring", 6e-7), ("limits", 9e-7), ("manipulability", 7e-7)], ids=str)
def test_reaching_at_1_khz_with_the_exact_main_term_the_error_equals_the_single_task_run_within_1e_6(kr5, name, bound):
    """Example 1's offset for the position task from REACH_START (0.47 m), 6 s at dt = 1 ms, the
    main term J_r^+ (sigma_min(J_v) >= 0.05 throughout, so eps = 0): J_r u = F(r) - dr/dt
    whatever u_0, and only the Euler step's second order separates the two runs. Measured
    deviation / measure at the end, single-task -> prioritized: centring 5.4e-7, 0.482 -> 0.406;
    limits 8.0e-7, H - 6: 1.366 -> 1.122; manipulability 5.9e-7, w: 0.1264 -> 0.1308."""
    objective, dt, task = objectives(kr5)[name], 0.001, position_task(kr5)
    rule = EXACT_AWAY_FROM_SINGULARITIES
    single = run(kr5, AdaptiveDampingLaw(task, LinearControl(GAIN), rule), REACH_START, EXAMPLE_1_OFFSET, dt=dt)
    law = PrioritizedControlLaw(task, LinearControl(GAIN), objective, rule)
    prioritized = run(kr5, law, REACH_START, EXAMPLE_1_OFFSET, dt=dt)
    deviation = task_deviation(single, prioritized)
    assert law.singularity.damping == 0.0
    assert np.abs(single.task_values[-1]).max() < 1e-4
    assert deviation <= bound, f"the task's error differs from the single-task run by {deviation:.3g}"
    single_end, prioritized_end = measures(kr5, objective, np.array([single.positions[-1], prioritized.positions[-1]]))
    improved = prioritized_end > single_end if name == "manipulability" else prioritized_end < single_end
    assert improved, f"{objective!r}: {single_end:.5f} (single task) -> {prioritized_end:.5f}"


def test_reaching_the_deviation_is_first_order_in_dt_with_the_exact_main_term_and_has_a_damping_floor(kr5):
    """The same reach, centring gain 0.3, at dt = 10, 5, 2.5 ms. The projected term is exact
    (above), so what remains is (a) the integrator's second order, O(dt |N u_0|^2), and (b) with
    a damped main term, its task-space gain J J^{+(eps)} = U diag(sigma^2 / (sigma^2 + eps)) U^T,
    which depends on q and so differs between runs whose q differ. With eps = 0 (Chiaverini's
    form away from singularities) only (a) is left: the deviation halves with dt (3.9e-6,
    2.0e-6, 9.7e-7). With the notes' constant eps = 1e-3, (b) adds a floor that dt does not
    shrink (4.8e-6, 3.1e-6, 2.9e-6)."""
    task = position_task(kr5)
    deviations = {}
    for damping in (1e-3, EXACT_AWAY_FROM_SINGULARITIES):
        for dt in (0.01, 0.005, 0.0025):
            if isinstance(damping, AdaptiveDamping):
                single_law = AdaptiveDampingLaw(task, LinearControl(GAIN), damping)
            else:
                single_law = KinematicControlLaw(task, LinearControl(GAIN), damping)
            single = run(kr5, single_law, REACH_START, EXAMPLE_1_OFFSET, dt=dt)
            law = PrioritizedControlLaw(task, LinearControl(GAIN), JointCentring(kr5, 0.3), damping)
            deviations[repr(damping), dt] = task_deviation(single, run(kr5, law, REACH_START, EXAMPLE_1_OFFSET, dt=dt))
    exact = [deviations[repr(EXACT_AWAY_FROM_SINGULARITIES), dt] for dt in (0.01, 0.005, 0.0025)]
    damped = [deviations[repr(1e-3), dt] for dt in (0.01, 0.005, 0.0025)]
    ratios = [exact[0] / exact[1], exact[1] / exact[2]]
    assert all(1.8 <= ratio <= 2.2 for ratio in ratios), f"eps = 0: {exact}, ratios {ratios}"
    assert damped[2] >= 2.5 * exact[2], f"eps = 1e-3: {damped} against eps = 0: {exact}"
    assert max(damped) <= 1e-5, f"eps = 1e-3: {damped}"


# The objectives ---------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["centring", "limits", "manipulability"])
def test_gradients_equal_central_finite_differences(kr5, name):
    objective = objectives(kr5)[name]
    kinematics = Kinematics(kr5)
    rng = np.random.default_rng(5)
    h = 1e-6
    for _ in range(10):
        q = rng.uniform(kr5.lower + 0.1, kr5.upper - 0.1)
        kinematics.update(q)
        gradient = objective.gradient(kinematics)
        numeric = np.empty(kr5.nq)
        for k in range(kr5.nq):
            step = np.zeros(kr5.nq)
            step[k] = h
            kinematics.update(q + step)
            plus = objective.measure(kinematics)
            kinematics.update(q - step)
            numeric[k] = (plus - objective.measure(kinematics)) / (2 * h)
        scale = max(np.abs(numeric).max(), 1e-3)
        np.testing.assert_allclose(gradient, numeric, atol=1e-6 * scale, err_msg=f"{objective!r} at q = {q}")


def test_velocities_point_to_improvement(kr5):
    """u_0 = -gain grad m for centring and limits (lowered), +gain grad w for manipulability (raised)."""
    kinematics = Kinematics(kr5)
    kinematics.update(START)
    for name, objective in objectives(kr5).items():
        velocity, gradient = objective.velocity(kinematics), objective.gradient(kinematics)
        sign = 1.0 if name == "manipulability" else -1.0
        np.testing.assert_allclose(velocity, sign * objective.gain * gradient, err_msg=name)


def test_manipulability_gradient_is_defined_at_a_singularity_and_points_out_of_it(kr5):
    """At the stretched elbow (wrist straight, q3 near -1.547) w = 0 and w tr(J^+ dJ) would be
    0 * inf; the SVD form gives the direction in which w grows."""
    objective = Manipulability(kr5, "tool0", 1.0)
    kinematics = Kinematics(kr5)
    q = np.array([1.57, -1.57, 0.0, 0.0, 0.0, 0.0])

    def sigma_min(q3: float) -> float:
        q[2] = q3
        kinematics.update(q)
        return np.linalg.svd(kinematics.jacobian(kr5.frame_id("tool0"))[:3], compute_uv=False)[-1]

    low, high = -1.6, -1.5  # golden-section search for the kink sigma_min = |f(q3)| = 0
    ratio = (np.sqrt(5.0) - 1.0) / 2.0
    for _ in range(80):
        a, b = high - ratio * (high - low), low + ratio * (high - low)
        low, high = (low, b) if sigma_min(a) < sigma_min(b) else (a, high)
    assert sigma_min(0.5 * (low + high)) < 1e-9
    w_before = objective.measure(kinematics)
    assert w_before < 1e-10
    gradient = objective.gradient(kinematics)
    assert np.all(np.isfinite(gradient)) and np.linalg.norm(gradient) > 1e-3, f"grad w = {gradient}"
    kinematics.update(q + 1e-3 * gradient / np.linalg.norm(gradient))
    assert objective.measure(kinematics) > 0.5e-3 * np.linalg.norm(gradient), "w does not grow along grad w"


def test_limit_distance_stays_finite_and_points_inwards_at_and_past_the_limits(kr5):
    objective = LimitDistance(kr5, 1.0)
    kinematics = Kinematics(kr5)
    for q, inward in ((kr5.lower.copy(), +1.0), (kr5.upper + 0.1, -1.0)):
        kinematics.update(q)
        velocity = objective.velocity(kinematics)
        assert np.all(np.isfinite(velocity)) and np.all(np.sign(velocity) == inward)


def test_misuse_is_refused_with_a_sentence(kr5):
    task = position_task(kr5)
    with pytest.raises(ValueError, match="at least one secondary objective"):
        PrioritizedControlLaw(task, LinearControl(GAIN), [])
    with pytest.raises(TypeError, match="not a SecondaryObjective"):
        PrioritizedControlLaw(task, LinearControl(GAIN), [np.zeros(6)])
    with pytest.raises(ValueError, match="gain"):
        JointCentring(kr5, 0.0)
    with pytest.raises(ValueError, match="part must be one of"):
        Manipulability(kr5, "tool0", 1.0, part="twist")
    with pytest.raises(ValueError, match="0 everywhere"):
        Manipulability(RobotModel.shipped("two_link_planar"), "tip", 1.0, part="full")
    with pytest.raises(ValueError, match="rank_tolerance"):
        PrioritizedControlLaw(task, LinearControl(GAIN), JointCentring(kr5, 1.0), rank_tolerance=-1.0)


def test_several_objectives_add_up_and_repr_says_what_the_law_is(kr5):
    centring, limits = JointCentring(kr5, 0.4), LimitDistance(kr5, 0.2)
    law = PrioritizedControlLaw(position_task(kr5), LinearControl(GAIN), [centring, limits], EPS)
    kinematics = Kinematics(kr5)
    kinematics.update(START)
    law.compute(kinematics, PoseReference(np.zeros(3)))
    np.testing.assert_allclose(law.last.secondary, centring.velocity(kinematics) + limits.velocity(kinematics))
    assert "JointCentring(gain=0.4)" in repr(law) and "LimitDistance(gain=0.2)" in repr(law)
    assert repr(Manipulability(kr5, "tool0", 10.0)) == "Manipulability(frame='tool0', part='linear', gain=10.0)"
