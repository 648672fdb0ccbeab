"""robot_sim's inverse kinematics: the notes' kinematic controller run on the model (no ROS).

Every solution is checked by forward kinematics computed here with pinocchio directly, not
with the solver's own error measure.
"""

from __future__ import annotations

import time

import numpy as np
import pinocchio as pin
import pytest

from control_core.inverse_kinematics import InverseKinematics
from control_core.model.robot_model import RobotModel, UnknownFrame
from control_core.references.pose_reference import PoseReference

SEED = 20261214
POSES = 1000  # >= 200 asked; 1000 resolve a 99 % rate better and take a few seconds


@pytest.fixture(scope="module")
def kr5() -> RobotModel:
    return RobotModel.shipped("kuka_kr5")


@pytest.fixture(scope="module")
def planar() -> RobotModel:
    return RobotModel.shipped("two_link_planar")


def forward_kinematics(robot: RobotModel, frame: str, q: np.ndarray) -> pin.SE3:
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    return data.oMf[robot.model.getFrameId(frame)].copy()


def pose_at(robot: RobotModel, frame: str, q: np.ndarray) -> PoseReference:
    placement = forward_kinematics(robot, frame, q)
    return PoseReference(placement.translation.copy(), placement.rotation.copy())


def pose_errors(robot: RobotModel, frame: str, q: np.ndarray, target: PoseReference) -> tuple[float, float]:
    """||s_e - s_d|| [m] and the angle of R_d^T R_e [rad] at q."""
    placement = forward_kinematics(robot, frame, q)
    position_error = float(np.linalg.norm(placement.translation - target.position))
    return position_error, float(np.linalg.norm(pin.log3(target.rotation.T @ placement.rotation)))


def within_limits(robot: RobotModel, q: np.ndarray) -> bool:
    return bool(np.all(q >= robot.lower) and np.all(q <= robot.upper))


def solve_random_poses(robot: RobotModel, solver: InverseKinematics, frame: str) -> dict[str, object]:
    """Solve POSES targets from FK of random q within the limits, each from the robot's own
    start configuration; returns the results, targets and solve times [s]."""
    rng = np.random.default_rng(SEED)
    targets = [pose_at(robot, frame, rng.uniform(robot.lower, robot.upper)) for _ in range(POSES)]
    results, times = [], []
    for target in targets:
        start = time.perf_counter()
        results.append(solver.solve(target, robot.initial_positions))
        times.append(time.perf_counter() - start)
    return {"targets": targets, "results": results, "times": np.array(times)}


def report(record_property, name: str, results: list, times: np.ndarray) -> str:
    """The figures of a run, printed (pytest -s) and recorded as properties (junit XML)."""
    figures = {
        "success_rate": sum(r.success for r in results) / len(results),
        "median_iterations": float(np.median([r.iterations for r in results])),
        "mean_restarts": float(np.mean([r.restarts for r in results])),
        "median_solve_ms": float(np.median(times) * 1e3),
        "p90_solve_ms": float(np.percentile(times, 90) * 1e3),
    }
    for key, value in figures.items():
        record_property(f"{name}_{key}", value)
    line = f"{name}: " + ", ".join(f"{key} {value:.3g}" for key, value in figures.items())
    print(line)
    return line


def test_random_reachable_kr5_poses_are_solved_from_the_start_configuration(kr5, record_property):
    solver = InverseKinematics(kr5, "tool0", seed=1)
    run = solve_random_poses(kr5, solver, "tool0")
    figures = report(record_property, "kr5_full_pose", run["results"], run["times"])
    solved = [(r, t) for r, t in zip(run["results"], run["targets"], strict=True) if r.success]
    assert len(solved) >= 0.99 * POSES, f"expected >= 99 % of {POSES} reachable poses solved; {figures}"
    for result, target in solved:
        assert within_limits(kr5, result.positions), f"solution {result.positions} outside the joint limits"
        position_error, orientation_error = pose_errors(kr5, "tool0", result.positions, target)
        assert position_error <= solver.position_tolerance, f"FK position error {position_error} m"
        assert orientation_error <= solver.orientation_tolerance, f"FK orientation error {orientation_error} rad"
        assert result.position_error == pytest.approx(position_error, abs=1e-12)
        assert result.orientation_error == pytest.approx(orientation_error, abs=1e-9)
        assert result.reason == ""


def test_a_pose_near_the_current_one_is_solved_from_the_seed_without_restarts(kr5):
    solver = InverseKinematics(kr5, "tool0", seed=2)
    rng = np.random.default_rng(SEED + 1)
    cases = 0
    while cases < 20:
        current = rng.uniform(kr5.lower + 0.2, kr5.upper - 0.2)
        if abs(current[4]) < 0.3:  # the wrist singularity a5 = 0 makes a4 and a6 trade off
            continue
        cases += 1
        nearby = current + rng.uniform(-0.05, 0.05, kr5.nq)
        result = solver.solve(pose_at(kr5, "tool0", nearby), current)
        assert result.success and result.restarts == 0, f"from {current} to FK({nearby}): {result}"
        assert np.abs(result.positions - nearby).max() < 0.05, (
            f"expected the solution nearest the seed, about {nearby}, got {result.positions}"
        )
        assert result.iterations <= 30, f"a nearby pose took {result.iterations} iterations"


def test_a_pose_2_m_away_is_refused_before_trying(kr5):
    solver = InverseKinematics(kr5, "tool0", seed=3)
    result = solver.solve(PoseReference(np.array([2.0, 0.0, 0.3])), kr5.initial_positions)
    assert not result.success and result.iterations == 0
    assert "beyond the arm's reach" in result.reason and "position error at least" in result.reason, result.reason
    assert "\n" not in result.reason
    np.testing.assert_array_equal(result.positions, kr5.initial_positions)


# The wrist centre (joint_a5's origin) is at most 0.365 + |(0.09, 0, -0.405)| = 0.780 m from
# the shoulder (joint_a2's origin, on a circle of radius 0.075 m at height 0.335 m), and tool0
# is 0.08 m beyond it along joint_a6's axis, tool0's z. At s_d = (0.8, 0, 0.335) with z pointing
# back at the base the wrist centre would be at (0.88, 0, 0.335), 0.805 m from the nearest
# shoulder position: no configuration attains it, though with z pointing away it is reachable.
WRIST_TEST_POSITION = np.array([0.8, 0.0, 0.335])
Z_INWARD = np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])  # columns x, y, z
Z_OUTWARD = np.array([[0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]])


def test_a_reachable_position_with_an_orientation_the_wrist_cannot_attain_is_refused(kr5):
    solver = InverseKinematics(kr5, "tool0", seed=4)
    reachable = solver.solve(PoseReference(WRIST_TEST_POSITION, Z_OUTWARD), kr5.initial_positions)
    assert reachable.success, f"the position with the tool pointing away should be solvable: {reachable}"
    result = solver.solve(PoseReference(WRIST_TEST_POSITION, Z_INWARD), kr5.initial_positions)
    assert not result.success and result.restarts == solver.restarts
    assert within_limits(kr5, result.positions)
    assert result.position_error > solver.position_tolerance or result.orientation_error > solver.orientation_tolerance
    assert "\n" not in result.reason
    assert f"best {result.position_error:.3g} m, {result.orientation_error:.3g} rad" in result.reason, result.reason
    assert "not reached within 0.0001 m / 0.001 rad after 50 restarts" in result.reason, result.reason


def test_two_link_planar_positions_are_solved_position_only(planar, record_property):
    solver = InverseKinematics(planar, "tip", seed=5, position_only=True)
    run = solve_random_poses(planar, solver, "tip")
    figures = report(record_property, "two_link_planar_position", run["results"], run["times"])
    solved = [(r, t) for r, t in zip(run["results"], run["targets"], strict=True) if r.success]
    assert len(solved) >= 0.99 * POSES, f"expected >= 99 % of {POSES} reachable positions solved; {figures}"
    for result, target in solved:
        assert within_limits(planar, result.positions)
        position_error, _ = pose_errors(planar, "tip", result.positions, target)
        assert position_error <= solver.position_tolerance, f"FK position error {position_error} m"


def test_the_same_seed_gives_the_same_solutions(kr5):
    target = PoseReference(WRIST_TEST_POSITION, Z_OUTWARD)  # needs a restart from the start configuration
    first, second = (InverseKinematics(kr5, "tool0", seed=6).solve(target, kr5.initial_positions) for _ in range(2))
    np.testing.assert_array_equal(first.positions, second.positions)
    assert (first.iterations, first.restarts) == (second.iterations, second.restarts)


@pytest.mark.parametrize(
    ("arguments", "name"),
    [
        ({"position_tolerance": 0.0}, "position_tolerance"),
        ({"position_tolerance": float("nan")}, "position_tolerance"),
        ({"orientation_tolerance": -1e-3}, "orientation_tolerance"),
        ({"max_iterations": 0}, "max_iterations"),
        ({"max_iterations": 10.5}, "max_iterations"),
        ({"max_iterations": True}, "max_iterations"),
        ({"restarts": -1}, "restarts"),
        ({"restarts": 2.0}, "restarts"),
        ({"step": 0.0}, "step"),
        ({"step": 0.5}, "step"),
        ({"step": float("inf")}, "step"),
        ({"seed": 1.5}, "seed"),
    ],
)
def test_bad_arguments_are_refused_with_their_name(kr5, arguments, name):
    with pytest.raises(ValueError, match=name):
        InverseKinematics(kr5, "tool0", **arguments)


def test_an_unknown_frame_is_refused_with_the_frames_there_are(kr5):
    with pytest.raises(UnknownFrame, match="tool0"):
        InverseKinematics(kr5, "gripper")


def test_a_seed_of_the_wrong_size_is_refused(kr5):
    solver = InverseKinematics(kr5, "tool0")
    with pytest.raises(ValueError, match="seed_positions"):
        solver.solve(PoseReference(np.array([0.5, 0.0, 0.5])), np.zeros(5))


@pytest.mark.parametrize(
    ("target", "words"),
    [
        (PoseReference(np.array([0.5, 0.0, 0.5]), 2.0 * np.eye(3)), "not a rotation matrix"),
        (PoseReference(np.array([0.5, 0.0, 0.5]), np.diag([1.0, 1.0, -1.0])), "not a rotation matrix"),
        (PoseReference(np.array([0.5, np.nan, 0.5])), "non-finite"),
        (PoseReference(np.zeros(2)), "shape"),
    ],
)
def test_a_target_that_is_not_a_pose_is_refused_with_the_reason(kr5, target, words):
    result = InverseKinematics(kr5, "tool0").solve(target, kr5.initial_positions)
    assert not result.success and words in result.reason, result.reason
    assert result.iterations == 0
