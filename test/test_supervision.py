"""The supervisor stops the robot before a joint limit or an obstacle (notes 000, "Analysis:
Unconsidered Constraints")."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from control_core.control.supervision import Sphere, Supervisor
from control_core.model.robot_model import Kinematics, RobotModel
from control_core.simulation.simulator import SimulatedRobot
from graph_tools.examples import EXAMPLES, controller_for, trajectory_for

DT = 0.01
KR5 = RobotModel.shipped("kuka_kr5")
TWO_LINK = RobotModel.shipped("two_link_planar")
TOOL = KR5.frame_id("tool0")
RADIUS, SAFETY = 0.05, 0.05


def example_1_run(supervisor: Supervisor | None, obstacle: Sphere, cycles: int = 600):
    """Example 1 (F = -2 r) on the KR5 with limits enforced, each command through the supervisor if any.

    Returns the tool's clearance to the obstacle's surface at every cycle, the first refusal's
    (t, reason), and the final configuration.
    """
    example = EXAMPLES["example1_linear"]
    sim = SimulatedRobot(KR5, DT, enforce_limits=True)
    trajectory, law, kinematics = (
        trajectory_for(example, KR5, sim.q),
        controller_for(example, KR5, KR5.initial_positions).law,
        Kinematics(KR5),
    )
    clearances, first_stop = [], None
    for _ in range(cycles):
        kinematics.update(sim.q)
        step = law.compute(kinematics, trajectory.sample(sim.time))
        clearances.append(np.linalg.norm(kinematics.placement(TOOL).translation - obstacle.center) - obstacle.radius)
        command = step.command
        if supervisor is not None:
            verdict = supervisor.check(sim.q, command)
            command = verdict.command
            if not verdict.allowed and first_stop is None:
                first_stop = (sim.time, verdict.reason)
        sim.set_velocity_command(command)
        sim.step()
    kinematics.update(sim.q)
    clearances.append(np.linalg.norm(kinematics.placement(TOOL).translation - obstacle.center) - obstacle.radius)
    return np.array(clearances), first_stop, sim.q.copy()


def sphere_on_the_straight_path() -> Sphere:
    """A sphere centred half-way between the tool's start and Example 1's target."""
    kinematics = Kinematics(KR5)
    start = kinematics.placement(TOOL).translation.copy()
    target = trajectory_for(EXAMPLES["example1_linear"], KR5, KR5.initial_positions).sample(0.0).position
    return Sphere(tuple(0.5 * (start + target)), RADIUS, "sphere_1")


def test_unsupervised_example_1_runs_through_the_sphere():
    obstacle = sphere_on_the_straight_path()
    clearances, _, _ = example_1_run(None, obstacle)
    assert clearances.min() < 0.0, f"the tool should enter the sphere, its least clearance is {clearances.min():.4g} m"


def test_supervised_example_1_stops_before_the_safety_distance_and_says_why():
    obstacle = sphere_on_the_straight_path()
    supervisor = Supervisor(KR5, 0.05, [obstacle], ["tool0"], SAFETY, DT)
    clearances, first_stop, q_final = example_1_run(supervisor, obstacle)
    assert clearances.min() >= SAFETY - 1e-9, f"least clearance {clearances.min():.4g} m < safety {SAFETY} m"
    assert first_stop is not None, "the supervisor never stopped the robot"
    t, reason = first_stop
    assert "tool0" in reason and "sphere_1" in reason and reason.startswith("stop:"), reason
    print(f"\nfirst stop at t = {t:.2f} s: {reason}; least clearance {clearances.min():.4f} m")
    # The law keeps pushing into the sphere: the robot stays stopped (the supervisor only stops it).
    assert supervisor.stop_count > 500
    assert clearances[-1] == pytest.approx(clearances.min())

    # A command moving away is allowed again, one moving closer is not.
    kinematics = Kinematics(KR5)
    kinematics.update(q_final)
    outward = kinematics.placement(TOOL).translation - obstacle.center
    away = np.linalg.pinv(kinematics.jacobian(TOOL)[:3]) @ (outward / np.linalg.norm(outward))  # 1 m/s
    assert supervisor.check(q_final, away).allowed
    closer = supervisor.check(q_final, -away)
    assert not closer.allowed and "tool0" in closer.reason
    np.testing.assert_array_equal(closer.command, 0.0)


def test_a_link_frame_with_a_radius_is_named_when_it_would_hit():
    """Several monitored frames: the one about to hit (link_4, 0.08 m sphere about it) is named, and
    the frame's radius counts in the distance."""
    q, u = KR5.initial_positions.copy(), np.array([0.0, 0.5, 0.0, 0.0, 0.0, 0.0])
    kinematics = Kinematics(KR5)
    kinematics.update(q)
    link = KR5.frame_id("link_4")
    position, velocity = kinematics.placement(link).translation, kinematics.jacobian(link)[:3] @ u
    direction = velocity / np.linalg.norm(velocity)
    # The obstacle's surface 0.08 + SAFETY + half a step ahead of link_4's sphere.
    step = np.linalg.norm(velocity) * DT
    obstacle = Sphere(tuple(position + direction * (0.1 + 0.08 + SAFETY + 0.5 * step)), 0.1, "pillar")
    supervisor = Supervisor(KR5, 0.05, [obstacle], [("tool0", 0.02), ("link_4", 0.08)], SAFETY, DT)
    verdict = supervisor.check(q, u)
    assert not verdict.allowed
    assert "link_4" in verdict.reason and "pillar" in verdict.reason and "tool0" not in verdict.reason, verdict.reason
    clearance = supervisor.obstacle_clearances(q)[1, 0]
    assert clearance == pytest.approx(SAFETY + 0.5 * step)
    assert supervisor.check(q, -u).allowed
    # Without the 0.08 m radius about link_4 the same command passes.
    assert Supervisor(KR5, 0.05, [obstacle], ["tool0", "link_4"], SAFETY, DT).check(q, u).allowed


def test_constant_velocity_into_a_joint_limit_stops_within_the_margin():
    """joint_a2 driven at +0.5 rad/s toward its upper limit 0.785 rad: stopped at most one step short of
    upper - margin; without the supervisor the sim runs it into the limit itself."""
    margin, speed, joint = 0.05, 0.5, 1
    u = np.zeros(KR5.nq)
    u[joint] = speed
    upper = KR5.upper[joint]
    supervisor = Supervisor(KR5, margin, dt=DT)
    positions = {}
    for supervised in (False, True):
        sim = SimulatedRobot(KR5, DT, enforce_limits=True)
        first_stop = None
        for _ in range(round((upper - sim.q[joint]) / speed / DT) + 100):
            command = u
            if supervised:
                verdict = supervisor.check(sim.q, u)
                command = verdict.command
                if not verdict.allowed and first_stop is None:
                    first_stop = verdict.reason
            sim.set_velocity_command(command)
            sim.step()
        positions[supervised] = sim.q[joint]
    assert positions[False] == pytest.approx(upper)
    assert upper - margin - speed * DT < positions[True] <= upper - margin, positions
    assert first_stop.startswith("stop: joint_a2") and "upper limit" in first_stop, first_stop
    print(f"\nstopped {upper - positions[True]:.4f} rad short of the limit (margin {margin}): {first_stop}")

    q = KR5.initial_positions.copy()
    q[joint] = positions[True]
    back = supervisor.check(q, -u)
    assert back.allowed and back.reason == "", back
    np.testing.assert_array_equal(back.command, -u)
    other = np.array([0.3, 0.0, 0.2, 0.0, 0.0, 0.0])  # other joints move, joint_a2 keeps its clearance
    assert supervisor.check(q, other).allowed


def test_inside_a_margin_only_commands_that_back_out_pass():
    """After a disturbance the robot is inside the margin: going deeper stops, holding or backing out passes
    and says where it is."""
    supervisor = Supervisor(KR5, 0.1, dt=DT)
    q = KR5.initial_positions.copy()
    q[2] = KR5.lower[2] + 0.03
    deeper, out = np.zeros(KR5.nq), np.zeros(KR5.nq)
    deeper[2], out[2] = -0.2, 0.2
    refused = supervisor.check(q, deeper)
    assert not refused.allowed and refused.reason.startswith("stop: joint_a3") and "lower limit" in refused.reason
    for command in (out, np.zeros(KR5.nq)):
        verdict = supervisor.check(q, command)
        assert verdict.allowed and verdict.reason.startswith("allowed: joint_a3"), verdict


def test_a_non_finite_command_is_stopped():
    verdict = Supervisor(KR5, 0.05).check(KR5.initial_positions, [0.0, np.nan, 0.0, 0.0, np.inf, 0.0])
    assert not verdict.allowed and "joint_a2" in verdict.reason and "joint_a5" in verdict.reason
    np.testing.assert_array_equal(verdict.command, 0.0)


@pytest.mark.parametrize(
    ("arguments", "name"),
    [
        ({"limit_margin": -0.1}, "limit_margin"),
        ({"limit_margin": 4.0}, "limit_margin"),
        ({"safety_distance": np.nan}, "safety_distance"),
        ({"dt": 0.0}, "dt"),
        ({"frames": [("tool0", -1.0)]}, "radius"),
        ({"frames": ["no_such_frame"]}, "no_such_frame"),
    ],
)
def test_supervisor_refuses_bad_parameters_by_name(arguments, name):
    with pytest.raises(ValueError, match=name):
        Supervisor(KR5, **{"limit_margin": 0.05, **arguments})


def test_obstacles_refuse_bad_shapes():
    with pytest.raises(ValueError, match="center"):
        Sphere((0.0, 1.0), 0.1)
    with pytest.raises(ValueError, match="radius"):
        Sphere((0.0, 0.0, 1.0), -0.1)


# Invariance: whatever is commanded, a supervised robot that starts safe stays safe. ---------------
PLANAR_OBSTACLES = [Sphere((1.2, 0.0, 0.9), 0.2, "ball"), Sphere((-0.5, 0.0, -1.0), 0.3, "post")]
PLANAR_SUPERVISOR = Supervisor(TWO_LINK, 0.2, PLANAR_OBSTACLES, [("tip", 0.05), ("link_2", 0.1)], 0.1, DT)
commands = st.lists(
    st.lists(st.floats(min_value=-10.0, max_value=10.0, allow_nan=False), min_size=2, max_size=2),
    min_size=1,
    max_size=60,
)


#: Safe starts: one amid the obstacles, two near the joint limits.
STARTS = ([0.0, 0.5], [2.8, -2.8], [-2.85, 1.0])


@settings(max_examples=200, deadline=None)
@given(start=st.sampled_from(STARTS), commands=commands, hold=st.integers(min_value=1, max_value=10))
def test_a_supervised_robot_that_starts_safe_stays_safe(start, commands, hold):
    """Random command sequences, each held `hold` cycles, on the ideal integrator (the supervisor's
    prediction is then exact): no margin and no safety distance is ever crossed."""
    supervisor = PLANAR_SUPERVISOR
    sim = SimulatedRobot(TWO_LINK, DT, np.array(start), enforce_limits=False)
    assert supervisor.check(sim.q, np.zeros(2)).reason == "", f"start {start} is not clear"
    for command in commands:
        for _ in range(hold):
            sim.set_velocity_command(supervisor.check(sim.q, np.array(command)).command)
            sim.step()
            lower, upper = supervisor.joint_clearances(sim.q)
            assert min(lower.min(), upper.min()) >= supervisor.limit_margin - 1e-9, sim.q
            assert supervisor.obstacle_clearances(sim.q).min() >= supervisor.safety_distance - 1e-9, sim.q
