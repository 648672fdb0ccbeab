"""Adaptive damping near singularities: the rule, its diagnostics, equality with the constant-eps law
away from singularities, and what it does at singular starts (KR5 wrist at q5 = 0, Darwin Mini's
straight elbows), measured against the constant-eps law."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from control_core.closed_loop import ClosedLoopRun, run_closed_loop
from control_core.control.control_functions import LinearControl
from control_core.control.control_law import KinematicControlLaw, damped_pinv_solve
from control_core.control.failure_detection import RecoveringLaw, StallDetector
from control_core.control.singularity import (
    AdaptiveDamping,
    AdaptiveDampingLaw,
    SingularityDiagnostics,
    smallest_singular_value,
)
from control_core.model.robot_model import Kinematics, RobotModel
from control_core.references.pose_reference import PoseReference
from control_core.references.trajectories import Circle, ConstantPose, offset_pose
from control_core.simulation.simulator import SimulatedRobot
from control_core.tasks import MidpointTask, PoseTask, RelativePositionTask, StackedTask, Task

DT, EPS_0 = 0.01, 1e-3
#: A configuration away from singularities: sigma_min of the tool's J_geo = 0.133.
REACHED = np.array([1.57, -1.2, -0.4, 1.2, 0.9, 2.0])


@pytest.fixture(scope="module")
def kr5() -> RobotModel:
    return RobotModel.shipped("kuka_kr5")


@pytest.fixture(scope="module")
def arms() -> RobotModel:
    return RobotModel.shipped("darwin_mini_arms")


class Recorder:
    """Wraps a law; keeps sigma_min of J_r at every cycle."""

    def __init__(self, law: KinematicControlLaw) -> None:
        self.law, self.sigma_min, self.damping = law, [], []

    def compute(self, kinematics: Kinematics, reference: PoseReference):
        step = self.law.compute(kinematics, reference)
        self.sigma_min.append(smallest_singular_value(self.law.task.evaluate(kinematics, reference).jacobian))
        if isinstance(self.law, AdaptiveDampingLaw):
            self.damping.append(self.law.last.damping)
        return step


def errors(run: ClosedLoopRun) -> np.ndarray:
    """|r(q_k, t_k)| per cycle."""
    return np.linalg.norm(run.task_values, axis=1)


# The rule ------------------------------------------------------------------------------------


def test_rule_is_eps_0_above_the_threshold_and_grows_to_eps_0_plus_eps_max_at_zero():
    rule = AdaptiveDamping(eps_0=1e-3, sigma_threshold=0.1, eps_max=0.05)
    assert rule(0.5) == rule(0.1) == 1e-3
    assert rule(0.0) == pytest.approx(0.051)
    assert rule(0.05) == pytest.approx(1e-3 + 0.05 * (1 - 0.25))
    assert rule(0.1 - 1e-12) == pytest.approx(1e-3, abs=1e-12), "eps jumps at the threshold"
    sigmas = np.linspace(0.0, 0.2, 101)
    assert np.all(np.diff([rule(s) for s in sigmas]) <= 0.0), "eps should not grow with sigma_min"


@pytest.mark.parametrize(
    ("arguments", "name"),
    [
        ((-1e-3, 0.1, 0.05), "eps_0"),
        ((1e-3, -0.1, 0.05), "sigma_threshold"),
        ((1e-3, 0.1, float("nan")), "eps_max"),
        ((0.0, 0.1, 0.0), "both 0"),
    ],
)
def test_rule_refuses_bad_parameters_by_name(arguments, name):
    with pytest.raises(ValueError, match=name):
        AdaptiveDamping(*arguments)


def test_with_eps_0_zero_the_rule_is_the_exact_pseudoinverse_above_the_threshold(kr5):
    """Chiaverini's form: eps = 0 where sigma_min >= threshold, so J_r u = F(r) - dr/dt exactly."""
    rule = AdaptiveDamping(eps_0=0.0, sigma_threshold=0.05, eps_max=0.01)
    assert rule(0.05) == rule(1.0) == 0.0 and rule(0.0) == 0.01
    kinematics = Kinematics(kr5)
    kinematics.update(np.array([1.57, -1.57, 0.0, 1.2, 0.9, 2.0]))
    task = PoseTask(kr5, "tool0", aligned_axes="")
    law = AdaptiveDampingLaw(task, LinearControl(2.0), rule)
    reference = PoseReference(kinematics.pose(kr5.frame_id("tool0")).position + [0.1, -0.1, 0.2])
    evaluation = task.evaluate(kinematics, reference)
    u = law.compute(kinematics, reference).command
    assert law.singularity.damping == 0.0 and law.singularity.sigma_min > 0.05
    residual = np.abs(evaluation.jacobian @ u - (-2.0 * evaluation.value - evaluation.feedforward)).max()
    assert residual <= 1e-12, residual


def test_law_reports_sigma_min_and_the_eps_it_used(kr5):
    kinematics = Kinematics(kr5)
    kinematics.update(kr5.initial_positions)  # q5 = 0: the full pose's J_r is singular
    task = PoseTask(kr5, "tool0")
    rule = AdaptiveDamping(EPS_0, 0.1, 0.05)
    law = AdaptiveDampingLaw(task, LinearControl(2.0), rule)
    reference = PoseReference(np.array([0.1, 0.5, 0.7]), pin.exp3(np.array([0.0, 0.0, 0.5])))
    step = law.compute(kinematics, reference)
    evaluation = task.evaluate(kinematics, reference)
    sigma = np.linalg.svd(evaluation.jacobian, compute_uv=False)[-1]
    assert isinstance(law.last, SingularityDiagnostics)
    assert law.last.sigma_min == pytest.approx(sigma, abs=1e-15) and sigma < 1e-12
    assert law.last.damping == pytest.approx(0.051)
    rate = -2.0 * evaluation.value - evaluation.feedforward
    np.testing.assert_allclose(step.command, damped_pinv_solve(evaluation.jacobian, rate, 0.051), atol=1e-15)
    assert "AdaptiveDamping(eps_0=0.001, sigma_threshold=0.1, eps_max=0.05)" in repr(law)
    with pytest.raises(TypeError, match="AdaptiveDamping"):
        AdaptiveDampingLaw(task, LinearControl(2.0), 0.001)


def test_more_damping_never_brings_the_task_rate_closer_to_what_F_asks():
    """Why adaptive damping cannot make a singular direction converge faster than the constant
    eps_0 law: J J^{+(eps)} = U diag(sigma^2 / (sigma^2 + eps)) U^T, so the residual
    |J u(eps) - b| grows with eps along every singular direction. It buys smaller |u|."""
    rng = np.random.default_rng(2)
    for shape in [(3, 6), (6, 6), (4, 6)]:
        for _ in range(50):
            jacobian = rng.normal(size=shape) @ np.diag(rng.uniform(0.0, 1.0, shape[1]) ** 3)
            b = rng.normal(size=shape[0])
            residuals, speeds = [], []
            for eps in (1e-6, 1e-4, 1e-3, 1e-2, 0.05):
                u = damped_pinv_solve(jacobian, b, eps)
                residuals.append(np.linalg.norm(jacobian @ u - b))
                speeds.append(np.linalg.norm(u))
            assert np.all(np.diff(residuals) >= -1e-12), residuals
            assert np.all(np.diff(speeds) <= 1e-12), speeds


# Away from singularities ------------------------------------------------------------------


def kr5_reaching(robot: RobotModel, law: KinematicControlLaw) -> ClosedLoopRun:
    """Example 1's offset for the position task from UAIBot's q0, 6 s: sigma_min(J_v) >= 0.17."""
    kinematics = Kinematics(robot)
    kinematics.update(robot.initial_positions)
    target = offset_pose(kinematics.pose(robot.frame_id("tool0")), [-0.3, 0.2, -0.3], [0.0, 0.0, 0.0])
    return run_closed_loop(law, SimulatedRobot(robot, DT), target.sample, 600)


def example_3_task(robot: RobotModel, start: np.ndarray) -> Task:
    return StackedTask(
        [
            RelativePositionTask.from_configuration(robot, "left_hand", "right_hand", start),
            MidpointTask(robot, "left_hand", "right_hand"),
        ]
    )


def darwin_example_3(robot: RobotModel, law: KinematicControlLaw, start: np.ndarray, seconds: float = 12.0):
    ball = Circle(radius=0.05, center=[0.35, 0.0, 0.6], angular_speed=2 * np.pi / 3, plane="yz")
    return run_closed_loop(law, SimulatedRobot(robot, DT, start), ball.sample, round(seconds / DT))


@pytest.mark.parametrize("case", ["kr5_position", "darwin_example_3"])
def test_above_the_threshold_adaptive_damping_gives_the_constant_laws_commands(kr5, arms, case):
    """With sigma_min > threshold at every cycle and eps_0 = the constant eps, both laws make the
    same damped solve: the commands agree to 1e-12 (in fact bit for bit). Darwin's Example 3 runs
    close to the straight-elbow singularity (sigma_min 0.0049 .. 0.068), so its threshold is 0.004."""
    if case == "kr5_position":
        task, threshold = PoseTask(kr5, "tool0", aligned_axes=""), 0.1

        def runner(law):
            return kr5_reaching(kr5, law)

    else:
        task, threshold = example_3_task(arms, arms.initial_positions), 0.004

        def runner(law):
            return darwin_example_3(arms, law, arms.initial_positions)

    gain = LinearControl(2.0 if case == "kr5_position" else 5.0)
    constant = Recorder(KinematicControlLaw(task, gain, EPS_0))
    adaptive = Recorder(AdaptiveDampingLaw(task, gain, AdaptiveDamping(EPS_0, threshold, 0.05)))
    constant_run, adaptive_run = runner(constant), runner(adaptive)
    assert min(constant.sigma_min) > threshold, f"sigma_min fell to {min(constant.sigma_min):.3g}"
    assert set(adaptive.damping) == {EPS_0}
    difference = np.abs(adaptive_run.commands - constant_run.commands).max()
    assert difference <= 1e-12, f"commands differ by {difference:.3g}"


# Singular starts ------------------------------------------------------------------------


def kr5_turn_at_the_wrist_singularity(robot: RobotModel, law: KinematicControlLaw) -> ClosedLoopRun:
    """From UAIBot's q0 (q5 = 0: joints 4 and 6 aligned, rank J = 5), hold the tool's position and
    turn it 1 rad about the world's z: that twist has a 0.49 component along the lost direction.
    Full pose task, F = -2 r, limits enforced, 5 s."""
    kinematics = Kinematics(robot)
    kinematics.update(robot.initial_positions)
    pose = kinematics.pose(robot.frame_id("tool0"))
    target = ConstantPose(pose.position, pin.exp3(np.array([0.0, 0.0, 1.0])) @ pose.rotation)
    return run_closed_loop(law, SimulatedRobot(robot, DT), target.sample, 500)


def test_kr5_wrist_singularity_lost_direction_is_what_the_turn_needs(kr5):
    kinematics = Kinematics(kr5)
    kinematics.update(kr5.initial_positions)
    assert kr5.initial_positions[4] == 0.0
    u, sigma, _ = np.linalg.svd(kinematics.jacobian(kr5.frame_id("tool0")))
    assert sigma[-1] < 1e-15 and sigma[-2] > 0.19
    assert abs(u[5, -1]) > 0.45, f"the lost twist {u[:, -1].round(3)} has no z rotation"


def test_kr5_at_q5_0_adaptive_damping_falls_faster_than_the_equally_damped_constant_law_and_slower_than_eps_0(kr5):
    """The measured trade, |r| from 0.650 (after 2 s, after 5 s) and peak |u|:
        constant eps_0 = 1e-3:            0.0127, 2.9e-4,  5.47 rad/s
        adaptive (1e-3, 0.1, 0.05):       0.303,  1.59e-3, 3.22 rad/s
        constant eps_0 + eps_max = 0.051: 0.308,  4.8e-2,  0.87 rad/s
    Against a constant law damped as much as the adaptive one is at sigma_min = 0, the adaptive
    law's error after 5 s is 30x smaller (equal while sigma_min(J_geo) is below the threshold,
    ahead once it is past); against the notes' constant eps_0 it is 5.4x larger, for a 1.7x
    lower peak joint speed. The constant eps_0 law does not stall at this singularity.
    (Measured on J_r instead of the frame's J_geo, the adaptive law ended at 1.17e-2: the axis
    rows' rank loss at the goal kept the damping raised.)"""
    task = PoseTask(kr5, "tool0")
    rule = AdaptiveDamping(EPS_0, 0.1, 0.05)
    laws = {
        "constant": KinematicControlLaw(task, LinearControl(2.0), EPS_0),
        "adaptive": AdaptiveDampingLaw(task, LinearControl(2.0), rule),
        "heavy": KinematicControlLaw(task, LinearControl(2.0), EPS_0 + rule.eps_max),
    }
    runs = {name: kr5_turn_at_the_wrist_singularity(kr5, law) for name, law in laws.items()}
    final = {name: errors(run)[-1] for name, run in runs.items()}
    peak = {name: np.abs(run.commands).max() for name, run in runs.items()}
    assert errors(runs["adaptive"])[0] == pytest.approx(0.65, abs=0.01)
    assert final["adaptive"] < 0.003, f"the adaptive law's error after 5 s is {final['adaptive']:.3g}"
    assert final["heavy"] > 10.0 * final["adaptive"], final
    assert peak["constant"] > 1.5 * peak["adaptive"], peak
    assert final["constant"] < final["adaptive"] / 3.0, final


def straight_elbows(robot: RobotModel) -> np.ndarray:
    """Example 3's shoulders with joints 2 and 3 of both arms at 0: both arms stretched, J_v of
    each hand rank 2, the stacked J_r rank 4."""
    q = robot.initial_positions.copy()
    q[[1, 2, 4, 5]] = 0.0
    return q


def test_darwin_straight_elbows_the_constant_law_escapes_and_adaptive_damping_stalls(arms):
    """The ball's target moved 5 cm towards the shoulders and down (+2 cm sideways) needs the
    radial motion a stretched arm has lost. F = -5 r, limits enforced, 5 s. |r|:
        constant eps_0 = 1e-3:            0.0735 -> 1.1e-6 (the elbows bend, sigma_min up to 0.032)
        adaptive (1e-3, 0.05, 0.01):      0.0735 -> 0.0138 (sigma_min stays below 0.0043)
        constant eps_0 + eps_max = 0.011: 0.0735 -> 0.0138
    Along a direction with singular value sigma the task falls at K sigma^2 / (sigma^2 + eps); the
    extra damping slows exactly the escape the constant law makes, so at an exact singularity
    adaptive damping behaves as the heavily damped constant law (peak |u| 0.67 against 0.73 rad/s)."""
    start = straight_elbows(arms)
    task = example_3_task(arms, start)
    kinematics = Kinematics(arms)
    kinematics.update(start)
    sigma = np.linalg.svd(task.evaluate(kinematics, PoseReference(np.zeros(3))).jacobian, compute_uv=False)
    assert np.all(sigma[-2:] < 1e-15) and sigma[-3] > 0.3
    hands = [kinematics.placement(arms.frame_id(f"{side}_hand")).translation for side in ("left", "right")]
    target = ConstantPose(0.5 * (hands[0] + hands[1]) + np.array([-0.05, 0.02, -0.05]), np.eye(3))
    rule = AdaptiveDamping(EPS_0, 0.05, 0.01)
    laws = {
        "constant": Recorder(KinematicControlLaw(task, LinearControl(5.0), EPS_0)),
        "adaptive": Recorder(AdaptiveDampingLaw(task, LinearControl(5.0), rule)),
        "heavy": Recorder(KinematicControlLaw(task, LinearControl(5.0), EPS_0 + rule.eps_max)),
    }
    final = {
        name: errors(run_closed_loop(law, SimulatedRobot(arms, DT, start), target.sample, 500))[-1]
        for name, law in laws.items()
    }
    assert final["constant"] < 1e-5, final
    assert final["adaptive"] > 1e-2 and final["heavy"] > 1e-2, final
    assert final["adaptive"] == pytest.approx(final["heavy"], rel=0.05), final
    assert max(laws["constant"].sigma_min) > 0.03 and max(laws["adaptive"].sigma_min) < 0.005


def test_darwin_example_3_from_straight_elbows_both_laws_keep_the_ball(arms):
    """Example 3's circle itself from straight elbows: after 5 s |r| is 0.0037 (constant, already
    Example 3's periodic ripple) and 0.0064 (adaptive, 0.05, 0.01)."""
    start = straight_elbows(arms)
    task = example_3_task(arms, start)
    rule = AdaptiveDamping(EPS_0, 0.05, 0.01)
    constant = darwin_example_3(arms, KinematicControlLaw(task, LinearControl(5.0), EPS_0), start, 5.0)
    adaptive = darwin_example_3(arms, AdaptiveDampingLaw(task, LinearControl(5.0), rule), start, 5.0)
    assert errors(constant)[0] == pytest.approx(0.073, abs=1e-3)
    assert errors(constant)[-1] < 0.005 and errors(adaptive)[-1] < 0.01
    assert errors(adaptive)[-1] > errors(constant)[-1]


def stall_detector() -> StallDetector:
    """The controller's default: stalled when ||r|| falls by less than 5 % in 1 s, unless below 1e-3."""
    return StallDetector(1.0, 0.05, 1e-3)


def inward_along_the_lost_directions(robot: RobotModel, start: np.ndarray, depth: float = 0.015) -> tuple:
    """Targets for Example 3's stack at straight elbows whose error lies wholly in the lost
    directions: J_r^T r = 0 exactly, so every damped law commands u = 0 (see singularity.py).

    With x_E, x_D the hands' errors, r = [x_E - x_D; (x_E + x_D) / 2] and
    J_r^T r = [J_E^T (1.25 x_E - 0.75 x_D); J_D^T (1.25 x_D - 0.75 x_E)]; both vanish when
    1.25 x_E - 0.75 x_D and 1.25 x_D - 0.75 x_E lie along the hands' lost directions l_E, l_D
    (each J_v's left singular vector of sigma = 0, pointing to its shoulder): x_E = -depth
    (1.25 l_E + 0.75 l_D), x_D = -depth (0.75 l_E + 1.25 l_D). Returns (relative offset
    s_ED0, midpoint target, J_r^T r at the start)."""
    kinematics = Kinematics(robot)
    kinematics.update(start)
    hands, lost = {}, {}
    for side in ("left", "right"):
        hands[side] = kinematics.placement(robot.frame_id(f"{side}_hand")).translation.copy()
        shoulder = kinematics.placement(robot.frame_id(f"{side}_link_1")).translation
        left_singular = np.linalg.svd(kinematics.jacobian(robot.frame_id(f"{side}_hand"))[:3])[0][:, -1]
        lost[side] = left_singular * np.sign(left_singular @ (shoulder - hands[side]))
    error_left = -depth * (1.25 * lost["left"] + 0.75 * lost["right"])
    error_right = -depth * (0.75 * lost["left"] + 1.25 * lost["right"])
    left, right = hands["left"] - error_left, hands["right"] - error_right
    offset, midpoint = left - right, 0.5 * (left + right)
    task = StackedTask(
        [RelativePositionTask(robot, "left_hand", "right_hand", offset), MidpointTask(robot, "left_hand", "right_hand")]
    )
    evaluation = task.evaluate(kinematics, PoseReference(midpoint))
    return offset, midpoint, evaluation.jacobian.T @ evaluation.value


def test_darwin_straight_elbows_error_in_the_lost_directions_stalls_every_damped_law_and_the_remedy_escapes(arms):
    """Where the constant-eps law really stalls, adaptive damping stalls too: |r| = 0.030 (both
    hands 3 cm inside a straight arm's reach, along it), J_r^T r = 2e-17, so u = J_r^T (J_r J_r^T
    + eps I)^{-1} r = 0 for every eps. Measured over 5 s: constant eps = 1e-3 |r| 0.0300 -> 0.0300
    (peak |u| 1.4e-3 rad/s, the rounding's slow growth), adaptive |r| unchanged, peak |u| 1.5e-15.
    What gets out is the failure detection's remedy around the adaptive law (the controller's
    failure_detection): stalled at 1.0 s, a 0.5 s random motion, then the law; every |r_i| < 1e-3
    from 5.4, 10.9, 10.0, 10.2, 6.2 s for seeds 0..4, |r| <= 4.2e-8 at 15 s."""
    start = straight_elbows(arms)
    offset, midpoint, gradient = inward_along_the_lost_directions(arms, start)
    assert np.abs(gradient).max() < 1e-15
    task = StackedTask(
        [RelativePositionTask(arms, "left_hand", "right_hand", offset), MidpointTask(arms, "left_hand", "right_hand")]
    )
    target = ConstantPose(midpoint, np.eye(3))
    rule = AdaptiveDamping(EPS_0, 0.05, 0.01)
    for law in (
        KinematicControlLaw(task, LinearControl(5.0), EPS_0),
        AdaptiveDampingLaw(task, LinearControl(5.0), rule),
    ):
        run = run_closed_loop(law, SimulatedRobot(arms, DT, start), target.sample, 500)
        assert errors(run)[0] == pytest.approx(0.03, abs=1e-4)
        assert errors(run)[-1] > 0.0299, f"{law!r} moved: |r| {errors(run)[-1]:.4g} after 5 s"
        assert np.abs(run.commands).max() < 0.01, f"{law!r}: peak |u| {np.abs(run.commands).max():.3g}"
    for seed in range(5):
        law = RecoveringLaw(AdaptiveDampingLaw(task, LinearControl(5.0), rule), stall_detector(), 0.5, 1.0, seed)
        final = run_closed_loop(law, SimulatedRobot(arms, DT, start), target.sample, 1500).task_values[-1]
        assert law.transitions[0].state == "stalled" and law.transitions[0].time == pytest.approx(1.0, abs=0.02)
        assert np.abs(final).max() < 1e-6, f"seed {seed}: |r| {np.linalg.norm(final):.3g} at 15 s"


def kr5_target_in_the_lost_direction(robot: RobotModel, turn: float = 0.5) -> PoseReference:
    """A full-pose target for UAIBot's q0 (q5 = 0) with J_r^T r = 0: a stall for every damped law.

    J_r = diag(I, M) J_geo with M the 3 x 3 map of the axis rows, and J_geo^T w = 0 for the
    lost twist w = [w_v; w_w]. So r = [mu w_v; r_axes] with M^T r_axes = mu w_w gives
    J_r^T r = mu J_geo^T w = 0. The orientation R_d = exp(turn k) R_e with the axis k found by
    a fixed-point iteration until M^T r_axes is parallel to w_w; then s_d = s_e - mu w_v."""
    kinematics = Kinematics(robot)
    kinematics.update(robot.initial_positions)
    tool = robot.frame_id("tool0")
    geometric = kinematics.jacobian(tool)
    lost = np.linalg.svd(geometric)[0][:, -1]
    pose, task = kinematics.pose(tool), PoseTask(robot, "tool0")
    lost_angular = lost[3:] / np.linalg.norm(lost[3:])
    axis = lost_angular.copy()
    for _ in range(200):
        rotation = pin.exp3(turn * axis) @ pose.rotation
        evaluation = task.evaluate(kinematics, PoseReference(pose.position, rotation))
        axis_map = evaluation.jacobian[3:] @ np.linalg.pinv(geometric[3:])  # M, from M J_w
        gradient = axis_map.T @ evaluation.value[3:]
        direction = gradient / np.linalg.norm(gradient) * np.sign(gradient @ lost_angular)
        axis = axis + 0.5 * (lost_angular - direction)
        axis /= np.linalg.norm(axis)
    mu = gradient @ lost[3:] / (lost[3:] @ lost[3:])
    return PoseReference(pose.position - mu * lost[:3], rotation)


def test_kr5_at_q5_0_error_in_the_lost_direction_stalls_the_adaptive_law_and_the_remedy_escapes(kr5):
    """UAIBot's q0, a target 0.21 m along x and turned 0.5 rad so that J_r^T r = 1e-16 (|r| = 0.272):
    the adaptive law (1e-3, 0.1, 0.05) commands |u| of rounding size and |r| stays put for 10 s
    (|u| starts at 1.5e-15 and rounding grows along the stall's unstable mode: 1e-15 for 10 s on
    one CPU, 4.5e-9 at 10 s on an AMD EPYC; either is nothing beside the K |r| = 0.54 rad/s a
    reachable error of that size gets, so the bound is 1e-6). With
    the failure detection's remedy around it: stalled at 1.0 s, a 0.5 s random motion, then
    every |r_i| < 1e-3 from 4.6 to 5.6 s (seeds 0..4), 3.3e-5 at 20 s. (The constant eps = 1e-3
    law, for which this stall is unstable, got out here by amplifying rounding, 1e-3 at 3.3 s:
    not something to rely on; Darwin's stall above held it for 5 s.)"""
    reference = kr5_target_in_the_lost_direction(kr5)
    task, rule = PoseTask(kr5, "tool0"), AdaptiveDamping(EPS_0, 0.1, 0.05)
    kinematics = Kinematics(kr5)
    kinematics.update(kr5.initial_positions)
    evaluation = task.evaluate(kinematics, reference)
    assert np.linalg.norm(evaluation.value) == pytest.approx(0.272, abs=1e-3)
    assert np.abs(evaluation.jacobian.T @ evaluation.value).max() < 1e-14
    target = ConstantPose(reference.position, reference.rotation)
    run = run_closed_loop(
        AdaptiveDampingLaw(task, LinearControl(2.0), rule), SimulatedRobot(kr5, DT), target.sample, 1000
    )
    assert np.abs(run.commands[0]).max() < 1e-14, "the first command is not of rounding size"
    assert np.abs(run.commands).max() < 1e-6 and errors(run)[-1] == pytest.approx(errors(run)[0], rel=1e-9)
    for seed in range(5):
        law = RecoveringLaw(AdaptiveDampingLaw(task, LinearControl(2.0), rule), stall_detector(), 0.5, 1.0, seed)
        final = run_closed_loop(law, SimulatedRobot(kr5, DT), target.sample, 1000).task_values[-1]
        assert law.transitions[0].state == "stalled" and law.transitions[0].time == pytest.approx(1.0, abs=0.02)
        assert np.abs(final).max() < 1e-3, f"seed {seed}: max |r_i| {np.abs(final).max():.3g} at 10 s"


@pytest.mark.parametrize(("position", "axes"), [("xyz", "xyz"), ("xyz", "z"), ("xz", "y"), ("", "xy"), ("xyz", "")])
def test_the_damping_measures_the_frames_motion_not_the_axis_rows_which_vanish_at_their_goal(kr5, position, axes):
    """J_m = [chosen rows of J_v; J_w] with axis rows, else J_r; the axis rows are a map of J_w
    (J_r's axis rows = M J_w). At a pose reached exactly, J_r's axis rows are 0 while J_m keeps
    the robot's own singular values."""
    kinematics = Kinematics(kr5)
    kinematics.update(REACHED)
    task = PoseTask(kr5, "tool0", position_components=position, aligned_axes=axes)
    pose = kinematics.pose(kr5.frame_id("tool0"))
    geometric = kinematics.jacobian(kr5.frame_id("tool0"))
    turned = PoseReference(pose.position + 0.1, pin.exp3(np.array([0.3, -0.2, 0.5])) @ pose.rotation)
    for reference in (turned, PoseReference(pose.position, pose.rotation)):
        evaluation = task.evaluate(kinematics, reference)
        rows = ["xyz".index(c) for c in position] + ([3, 4, 5] if axes else [])
        np.testing.assert_array_equal(evaluation.singularity_jacobian, geometric[rows])
        if axes:
            axis_map = evaluation.jacobian[len(position) :] @ np.linalg.pinv(geometric[3:])
            np.testing.assert_allclose(axis_map @ geometric[3:], evaluation.jacobian[len(position) :], atol=1e-12)
    if axes:
        assert smallest_singular_value(evaluation.jacobian) < 1e-12  # at the goal
    assert smallest_singular_value(evaluation.singularity_jacobian) > 0.05


def test_kr5_at_q5_0_with_a_small_eps_adaptive_damping_keeps_the_accuracy_and_bounds_the_joint_speed(kr5):
    """What adaptive damping is for: a small eps away from singularities without its joint speeds
    at one. The same turn at the wrist singularity, 5 s: constant eps = 1e-6 ends at 3.6e-5 but
    commands up to 90.8 rad/s (the sim clamps it to the limits, 6.5-11.5 rad/s); adaptive
    (eps_0 = 1e-6, threshold 0.1, eps_max 0.01) ends at 4.8e-5 with a peak of 2.71 rad/s."""
    task = PoseTask(kr5, "tool0")
    constant = kr5_turn_at_the_wrist_singularity(kr5, KinematicControlLaw(task, LinearControl(2.0), 1e-6))
    rule = AdaptiveDamping(1e-6, 0.1, 0.01)
    adaptive = kr5_turn_at_the_wrist_singularity(kr5, AdaptiveDampingLaw(task, LinearControl(2.0), rule))
    assert np.abs(constant.commands).max() > 5.0 * kr5.velocity_limit.max()
    assert np.all(np.abs(adaptive.commands) <= kr5.velocity_limit), "the adaptive law asked beyond the limits"
    assert errors(adaptive)[-1] < 1e-4 and errors(constant)[-1] < 1e-4, (errors(adaptive)[-1], errors(constant)[-1])
