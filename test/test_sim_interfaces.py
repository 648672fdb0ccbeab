"""The sim's four interfaces in the core: position, effort (dynamics), switching, limits, watchdog."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from control_core.model.dynamics import RigidBodyDynamics
from control_core.model.robot_model import RobotModel
from control_core.simulation.simulator import CommandRejected, Interface, SimulatedRobot

KR5 = RobotModel.shipped("kuka_kr5")
PLANAR = RobotModel.shipped("two_link_planar")


def sim_with_dynamics(robot=KR5, **kwargs) -> SimulatedRobot:
    return SimulatedRobot(robot, 0.01, dynamics=RigidBodyDynamics(robot), **kwargs)


def test_position_interface_reaches_the_target_exactly_at_no_more_than_the_velocity_limits():
    sim = sim_with_dynamics()
    target = sim.q + np.array([0.5, -0.3, 0.2, 1.0, -0.4, 2.0])
    sim.set_position_command(target)
    previous = sim.q.copy()
    for _ in range(100):
        sim.step()
        assert np.all(np.abs(sim.q - previous) <= KR5.velocity_limit * 0.01 * (1 + 1e-12))
        previous = sim.q.copy()
    np.testing.assert_array_equal(sim.q, target)
    assert sim.interface is Interface.POSITION


def test_position_targets_beyond_the_limits_are_clamped_and_counted():
    sim = sim_with_dynamics()
    sim.set_position_command(KR5.upper + 1.0)
    for _ in range(200):
        sim.step()
    np.testing.assert_array_equal(sim.q, KR5.upper)
    assert sim.counters[Interface.POSITION].clamped == 1


def test_effort_interface_holds_still_under_gravity_torque_and_falls_without_it():
    sim = sim_with_dynamics(PLANAR)
    start = sim.q.copy()
    gravity = sim.dynamics.gravity(start)
    sim.set_effort_command(gravity)
    for _ in range(100):
        sim.step()
    np.testing.assert_allclose(sim.q, start, atol=1e-6)
    sim.set_effort_command(np.zeros(2))
    for _ in range(20):
        sim.step()
    assert np.linalg.norm(sim.q - start) > 0.05, "with zero torque the arm must fall"
    np.testing.assert_array_equal(sim.effort, np.zeros(2))


def test_effort_is_clamped_to_the_effort_limits_and_positions_stay_within_theirs():
    sim = sim_with_dynamics(PLANAR)
    sim.set_effort_command(PLANAR.effort_limit * 5)
    assert sim.counters[Interface.EFFORT].clamped == 1
    for _ in range(300):
        sim.step()
        assert np.all(np.abs(sim.effort) <= PLANAR.effort_limit)
        assert np.all(sim.q >= PLANAR.lower) and np.all(sim.q <= PLANAR.upper)
        assert np.all(np.abs(sim.velocity) <= PLANAR.velocity_limit)


def test_effort_needs_a_dynamics_model():
    sim = SimulatedRobot(KR5, 0.01)
    with pytest.raises(CommandRejected, match="dynamics"):
        sim.set_effort_command(np.zeros(6))


@pytest.mark.parametrize("interface", ["velocity", "position", "effort"])
def test_watchdog_stops_the_robot_within_one_step_and_holds(interface):
    sim = sim_with_dynamics(PLANAR)
    moving = {
        "velocity": lambda: sim.set_velocity_command([1.0, -1.0]),
        "position": lambda: sim.set_position_command(sim.q + [1.0, -1.0]),
        "effort": lambda: sim.set_effort_command([5.0, -5.0]),
    }[interface]
    moving()
    for _ in range(10):
        sim.step()
    assert np.any(np.abs(sim.velocity) > 0.1), "the robot should be moving before the timeout"
    sim.expire()
    sim.step()
    stopped = sim.q.copy()
    assert np.all(np.abs(sim.velocity) < 0.05), f"still moving one step after the timeout: {sim.velocity}"
    for _ in range(200):
        sim.step()
    np.testing.assert_allclose(sim.q, stopped, atol=5e-3)
    moving()  # the next valid command clears the hold
    assert not sim.holding


def test_switching_interfaces_never_makes_the_robot_jump():
    sim = sim_with_dynamics(PLANAR)
    commands = [
        lambda: sim.set_velocity_command([0.5, 0.2]),
        lambda: sim.set_position_command(sim.q + [-0.3, 0.4]),
        lambda: sim.set_effort_command(sim.dynamics.gravity(sim.q) + [2.0, -1.0]),
        lambda: sim.set_velocity_command([-0.2, 0.1]),
        lambda: sim.set_position_command(sim.q),
    ]
    previous = sim.q.copy()
    for command in commands:
        command()
        for _ in range(30):
            sim.step()
            assert np.all(np.abs(sim.q - previous) <= PLANAR.velocity_limit * 0.01 + 1e-12)
            previous = sim.q.copy()


vectors = st.lists(
    st.one_of(st.floats(), st.sampled_from([1e308, -1e308, np.inf, -np.inf, np.nan])), min_size=0, max_size=9
)


@pytest.mark.parametrize("interface", ["velocity", "position", "effort"])
@settings(max_examples=1000, deadline=None)
@given(values=vectors)
def test_any_command_leaves_the_state_finite_and_within_limits(interface, values):
    sim = sim_with_dynamics(PLANAR)
    setter = {"velocity": sim.set_velocity_command, "position": sim.set_position_command}.get(
        interface, sim.set_effort_command
    )
    try:
        setter(values)
    except CommandRejected as refusal:
        assert "\n" not in str(refusal)
    for _ in range(3):
        sim.step()
    assert np.all(np.isfinite(sim.q)) and np.all(np.isfinite(sim.velocity)) and np.all(np.isfinite(sim.effort))
    assert np.all(sim.q >= PLANAR.lower) and np.all(sim.q <= PLANAR.upper)
    assert np.all(np.abs(sim.velocity) <= PLANAR.velocity_limit * (1 + 1e-12))
    if sim.interface is Interface.EFFORT:  # the ideal interfaces report the torque their motion needs
        assert np.all(np.abs(sim.effort) <= PLANAR.effort_limit)
    counters = sim.counters[Interface(interface)]
    assert counters.accepted + counters.rejected == 1


def drives_sim(robot=PLANAR) -> SimulatedRobot:
    from control_core.simulation.drives import CascadedDrives, DriveGains

    dynamics = RigidBodyDynamics(robot)
    drives = CascadedDrives(robot, DriveGains.for_robot(robot), 0.01 / dynamics.substeps, model=dynamics.model)
    return SimulatedRobot(robot, 0.01, dynamics=dynamics, drives=drives)


def test_with_drives_a_velocity_command_is_tracked_with_lag_and_no_steady_error():
    sim = drives_sim()
    command = np.array([0.3, -0.2])
    sim.set_velocity_command(command)
    sim.step()
    first_error = np.max(np.abs(sim.velocity - command) / np.abs(command))
    assert first_error > 0.1, f"a real drive does not follow a step at once (error {first_error:.3f})"
    for _ in range(100):
        sim.step()
    np.testing.assert_allclose(sim.velocity, command, rtol=0.02)
    assert np.all(np.abs(sim.effort) <= PLANAR.effort_limit)


def test_with_drives_a_position_command_settles_on_target_under_gravity():
    sim = drives_sim()
    target = sim.q + np.array([0.3, -0.3])
    sim.set_position_command(target)
    for _ in range(300):
        sim.step()
    np.testing.assert_allclose(sim.q, target, atol=1e-4)
