"""Stall detection and random-motion recovery (notes 000, "Analysis: Controller Fallibility")."""

from __future__ import annotations

import math

import numpy as np
import pytest

from control_core.closed_loop import run_closed_loop
from control_core.control.configuration import make_task
from control_core.control.control_functions import LinearControl
from control_core.control.control_law import KinematicControlLaw
from control_core.control.failure_detection import RecoveringLaw, StallDetector
from control_core.model.robot_model import Kinematics, RobotModel
from control_core.references.pose_reference import PoseReference
from control_core.simulation.simulator import SimulatedRobot
from graph_tools.examples import EXAMPLES, controller_for, trajectory_for

DT = 0.01


def feed(detector: StallDetector, errors, dt: float = DT) -> list[bool]:
    return [detector.update(k * dt, np.array([e, 0.0])) for k, e in enumerate(errors)]


# StallDetector -----------------------------------------------------------------------------
def test_constant_error_is_stalled_exactly_one_window_after_it_stopped_falling():
    detector = StallDetector(window=1.0, min_decrease=0.05, tolerance=1e-3)
    flags = feed(detector, [0.5] * 300)
    assert flags.index(True) == 100, f"first stalled sample {flags.index(True)}, expected 100 (t = 1.0 s)"
    assert all(flags[100:])
    assert detector.stalled_since == 0.0


def test_exponential_decay_of_the_linear_law_is_never_stalled():
    """||r|| = e^{-K t} with K = 2 1/s falls by 86 % per 1 s window; no stall down to the tolerance and below."""
    detector = StallDetector(window=1.0, min_decrease=0.05, tolerance=1e-3)
    assert not any(feed(detector, np.exp(-2.0 * DT * np.arange(1000))))


def test_constant_rate_of_the_saturated_law_is_never_stalled():
    """||r|| falling at A = 0.25 per second from 1: its slowest relative decrease per window is 25 %."""
    detector = StallDetector(window=1.0, min_decrease=0.05, tolerance=0.01)
    assert not any(feed(detector, np.maximum(1.0 - 0.25 * DT * np.arange(1000), 0.0)))


def test_converged_is_not_stalled_however_long_it_stays():
    detector = StallDetector(window=0.5, min_decrease=0.05, tolerance=1e-3)
    assert not any(feed(detector, [5e-4] * 500))
    assert detector.stalled_since is None


def test_a_rising_error_is_stalled():
    detector = StallDetector(window=1.0, min_decrease=0.05, tolerance=1e-3)
    assert feed(detector, 0.1 + 0.01 * DT * np.arange(200)).index(True) == 100


def test_a_jump_after_convergence_starts_a_fresh_window():
    """Converged, then the reference jumps: the new error is the mark, so falling from it is progress."""
    detector = StallDetector(window=1.0, min_decrease=0.05, tolerance=1e-3)
    errors = [5e-4] * 300 + list(0.5 * np.exp(-2.0 * DT * np.arange(500)))
    assert not any(feed(detector, errors))


def test_progress_clears_a_stall_and_reset_rearms():
    detector = StallDetector(window=1.0, min_decrease=0.05, tolerance=1e-3)
    feed(detector, [0.5] * 150)
    assert detector.stalled
    assert not detector.update(1.5, np.array([0.4]))  # fell by 20 %: progress
    feed(detector, [0.5] * 150)
    detector.reset()
    assert not detector.stalled and detector.stalled_since is None
    assert not detector.update(10.0, np.array([0.5]))
    assert detector.update(11.0, np.array([0.5]))


def test_the_measure_is_the_euclidean_norm():
    detector = StallDetector(window=1.0, min_decrease=0.05, tolerance=0.1)
    detector.update(0.0, np.array([0.06, 0.08]))
    assert detector.error == pytest.approx(0.1)
    assert detector.stalled_since is None  # ||r|| = 0.1 <= tolerance, though max |r_i| < 0.1 too


@pytest.mark.parametrize(
    ("arguments", "name"),
    [
        ({"window": 0.0}, "window"),
        ({"window": math.nan}, "window"),
        ({"min_decrease": 0.0}, "min_decrease"),
        ({"min_decrease": 1.0}, "min_decrease"),
        ({"tolerance": -1.0}, "tolerance"),
    ],
)
def test_detector_refuses_bad_parameters_by_name(arguments, name):
    with pytest.raises(ValueError, match=name):
        StallDetector(**arguments)


# RecoveringLaw on the two-link arm ---------------------------------------------------------
TWO_LINK = RobotModel.shipped("two_link_planar")


def position_law(robot: RobotModel) -> KinematicControlLaw:
    return KinematicControlLaw(make_task(robot, "position", robot.default_end_effector), LinearControl(2.0))


def run(law, robot: RobotModel, q0, target, seconds: float, enforce_limits: bool) -> tuple[np.ndarray, np.ndarray]:
    """The core loop towards a constant target. Returns t_k and ||r(q_k, t_k)||."""
    sim = SimulatedRobot(robot, DT, np.array(q0, dtype=float), enforce_limits)
    reference = PoseReference(np.array(target, dtype=float))
    history = run_closed_loop(law, sim, lambda _: reference, round(seconds / DT))
    return history.time, np.linalg.norm(history.task_values, axis=1)


def reached_at(times: np.ndarray, errors: np.ndarray, tolerance: float = 1e-3) -> float | None:
    """The first t from which ||r|| stays below the tolerance to the end of the run."""
    above = np.flatnonzero(errors >= tolerance)
    if above.size == 0:
        return float(times[0])
    return None if above[-1] + 1 >= len(times) else float(times[above[-1] + 1])


# The traps: (q0, target, enforce_limits, motion_duration, amplitude).
TRAPS = {
    # Stretched along x; the target on the arm's own axis, inside: the Jacobian's x row is 0, so u = 0.
    "stretched_target_on_axis": ([0.0, 0.0], [0.5, 0.0, 0.0], True, 0.5, 1.0),
    # The same singularity with the target straight behind the base (the notes' ideal integrator).
    "stretched_target_behind": ([0.0, 0.0], [-1.0, 0.0, 0.0], False, 0.5, 1.0),
    # Nearly stretched, target behind: the law folds the arm until joint 1 hits its limit at -pi with the
    # elbow on the target, ||r|| = 1. The basin is wide: a 0.25 rad motion (amplitude 1 rad/s for 0.5 s)
    # falls back into it every time, a 3 rad one (6 rad/s for 1 s) escapes.
    "joint_limit_trap": ([0.1, 0.0], [-1.0, 0.0, 0.0], True, 1.0, 6.0),
}
SEEDS = range(5)


@pytest.mark.parametrize("trap", sorted(TRAPS))
def test_plain_law_stays_stuck_for_10_s(trap):
    q0, target, enforce_limits, _, _ = TRAPS[trap]
    times, errors = run(position_law(TWO_LINK), TWO_LINK, q0, target, 10.0, enforce_limits)
    late = errors[times >= 2.0]
    assert late.min() > 0.9, f"{trap}: min ||r|| after 2 s is {late.min():.3g}, expected the law stuck above 0.9 m"


@pytest.mark.parametrize("trap", sorted(TRAPS))
def test_recovering_law_detects_the_stall_and_reaches_the_target(trap):
    q0, target, enforce_limits, duration, amplitude = TRAPS[trap]
    report = []
    for seed in SEEDS:
        law = RecoveringLaw(position_law(TWO_LINK), StallDetector(1.0, 0.05, 1e-3), duration, amplitude, seed)
        times, errors = run(law, TWO_LINK, q0, target, 20.0, enforce_limits)
        reached = reached_at(times, errors)
        states = [transition.state for transition in law.transitions]
        first_stall = next(tr.time for tr in law.transitions if tr.state == "stalled")
        report.append(f"seed {seed}: stalled at {first_stall:.2f} s, {law.stall_count} stalls, reached at {reached} s")
        assert states[:3] == ["stalled", "recovering", "tracking"], f"{trap}, seed {seed}: transitions {states}"
        assert reached is not None and errors[-1] < 1e-3, f"{trap}, seed {seed}: final ||r|| = {errors[-1]:.3g}"
        assert law.state == "tracking" and law.recovery_count == law.stall_count
    print(f"\n{trap}: " + "; ".join(report))


def test_stretched_arm_is_detected_one_window_in_and_recovers_in_seconds():
    """From t = 0 the error never moves: detected at exactly t = window, reached at about 5 s."""
    q0, target, enforce_limits, duration, amplitude = TRAPS["stretched_target_on_axis"]
    law = RecoveringLaw(position_law(TWO_LINK), StallDetector(1.0, 0.05, 1e-3), duration, amplitude, seed=0)
    times, errors = run(law, TWO_LINK, q0, target, 10.0, enforce_limits)
    assert law.transitions[0].time == pytest.approx(1.0)
    assert law.transitions[2].time == pytest.approx(1.5)  # the motion lasts motion_duration
    assert law.stall_count == 1
    assert reached_at(times, errors) < 6.0


@pytest.mark.parametrize("name", ["example1_linear", "example1_saturated"])
def test_example_1_never_stalls(name):
    """No false alarm on a law that works: the KR5 reaches Example 1's pose with the detector armed."""
    example, robot = EXAMPLES[name], RobotModel.shipped("kuka_kr5")
    sim = SimulatedRobot(robot, DT, enforce_limits=False)
    trajectory = trajectory_for(example, robot, sim.q)
    law = RecoveringLaw(
        controller_for(example, robot, robot.initial_positions).law, StallDetector(1.0, 0.05, 1e-3), seed=0
    )
    history = run_closed_loop(law, sim, trajectory.sample, example.cycles)
    assert law.stall_count == 0, law.transitions
    assert np.linalg.norm(history.task_values[-1]) < 1e-3


def test_example_2_is_stalled_only_if_the_tolerance_is_below_its_tracking_error():
    """Example 2's ||r|| ripples up to 0.02 while tracking the circle: a 1e-3 tolerance calls that a
    stall, a 0.03 one does not."""
    example, robot = EXAMPLES["example2_linear"], RobotModel.shipped("kuka_kr5")
    stalls = {}
    for tolerance in (1e-3, 0.03):
        sim = SimulatedRobot(robot, DT, enforce_limits=False)
        trajectory = trajectory_for(example, robot, sim.q)
        law = RecoveringLaw(
            controller_for(example, robot, robot.initial_positions).law,
            StallDetector(1.0, 0.05, tolerance),
            seed=0,
            max_recoveries=0,
        )
        run_closed_loop(law, sim, trajectory.sample, example.cycles)
        stalls[tolerance] = law.stall_count
    assert stalls[0.03] == 0 and stalls[1e-3] >= 1, stalls


# The random motion ---------------------------------------------------------------------------
def motion(seed: int, q0, robot: RobotModel = TWO_LINK, duration: float = 0.5, amplitude: float = 1.0):
    """The commands of one recovery from q0 on a stuck task (stretched arm), sampled every DT."""
    law = RecoveringLaw(position_law(robot), StallDetector(0.1, 0.05, 1e-3), duration, amplitude, seed)
    kinematics, reference = Kinematics(robot), PoseReference(np.array([0.5, 0.0, 0.0]))
    kinematics.update(np.array(q0, dtype=float))
    commands, states, k = [], [], 0
    while law.recovery_count == 0:
        commands.append(law.compute(kinematics, reference, k * DT).command)
        states.append(law.state)
        k += 1
    return np.array(commands)[np.array(states) != "tracking"], np.array(states)


def test_random_motion_is_smooth_within_the_limits_and_ends_at_rest():
    commands, states = motion(seed=3, q0=[0.0, 0.0], amplitude=20.0)  # above the 10 rad/s limit
    assert list(states[states != "tracking"][:2]) == ["stalled", "recovering"]
    assert len(commands) == 50  # 0.5 s at 0.01 s
    assert np.all(np.abs(commands) <= TWO_LINK.velocity_limit + 1e-12)
    assert np.max(np.abs(commands)) > 0.9 * TWO_LINK.velocity_limit.min()  # the fastest joint near its peak
    np.testing.assert_array_equal(commands[0], 0.0)
    assert np.max(np.abs(commands[-1])) < 0.01 * np.max(np.abs(commands))
    # sin^2 envelope: |du| per step <= a pi dt / T.
    assert np.max(np.abs(np.diff(commands, axis=0))) <= 10.0 * math.pi * DT / 0.5 + 1e-9


def test_random_motion_is_reproducible_from_the_seed_and_varies_with_it():
    first, _ = motion(seed=7, q0=[0.0, 0.0])
    again, _ = motion(seed=7, q0=[0.0, 0.0])
    other, _ = motion(seed=8, q0=[0.0, 0.0])
    np.testing.assert_array_equal(first, again)
    assert not np.allclose(first, other)


def test_random_motion_ends_within_the_position_limits():
    """Starting at 0.05 rad from joint 1's upper limit, the 0.25 rad move of every seed stays inside."""
    q0 = np.array([TWO_LINK.upper[0] - 0.05, 0.0])
    for seed in range(20):
        commands, _ = motion(seed, q0)
        q_end = q0 + commands.sum(axis=0) * DT
        assert np.all(q_end <= TWO_LINK.upper + 1e-9) and np.all(q_end >= TWO_LINK.lower - 1e-9), (seed, q_end)


def test_spent_recoveries_leave_the_law_stalled_and_its_command_unchanged():
    law = RecoveringLaw(position_law(TWO_LINK), StallDetector(1.0, 0.05, 1e-3), seed=0, max_recoveries=0)
    plain = position_law(TWO_LINK)
    kinematics, reference = Kinematics(TWO_LINK), PoseReference(np.array([0.6, 0.0, 0.3]))
    kinematics.update(np.array([0.0, 0.0]))
    for k in range(150):
        step = law.compute(kinematics, reference, k * DT)
    assert law.state == "stalled" and law.stall_count == 1 and law.recovery_count == 0
    np.testing.assert_array_equal(step.command, plain.compute(kinematics, reference).command)
    kinematics.update(np.array([0.3, 0.2]))  # the error falls: progress, the law is tracking again
    law.compute(kinematics, reference, 1.5)
    assert law.state == "tracking", law.transitions


@pytest.mark.parametrize(
    ("arguments", "name"),
    [
        ({"motion_duration": 0.0}, "motion_duration"),
        ({"amplitude": -1.0}, "amplitude"),
        ({"max_recoveries": -1}, "max_"),
    ],
)
def test_recovering_law_refuses_bad_parameters_by_name(arguments, name):
    with pytest.raises(ValueError, match=name):
        RecoveringLaw(position_law(TWO_LINK), StallDetector(), **arguments)
