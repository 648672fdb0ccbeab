"""Faults, with the real executables: kill -9 of each node of Example 1's graph mid-run, then
a restart. Each run converges again (every |r_i| < 1e-3, r evaluated by the monitor from the
published q towards Example 1's target), and no state is NaN or beyond a limit.

Figures printed per fault: time to stop, time to recover, messages lost. Bounds are behaviour
bounds a loaded 2-core machine meets, each explained where it is asserted.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from fault_graph import COMMAND_TIMEOUT, DT, EXAMPLE, KR5, FaultGraph
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from graph_tools.examples import trajectory_for
from graph_tools.processes import ros_args

#: serial: the stop, the gaps between commands and the commands after a kill are judged in wall time.
pytestmark = [pytest.mark.process, pytest.mark.serial]

#: The watchdog trips on the first sim step more than command_timeout after the last command;
#: 0.5 s more covers the timer jitter, the delivery of the last command and of the stopped
#: state to the monitor on a loaded machine (measured here: 0.11-0.13 s).
STOP_BOUND = COMMAND_TIMEOUT + 0.5
#: A moment in the run when the robot moves fast and is far from converged (Example 1 takes ~3 s).
MID_RUN = 0.6  # [s] after the robot starts moving


def _first(items, condition, start: int = 0):
    return next((i for i in range(start, len(items)) if condition(items[i])), None)


def _mid_run(run: FaultGraph) -> None:
    moving = _first(run.states, lambda s: np.any(s.qd != 0.0))
    run.wait(lambda: run.states[-1].wall - run.states[moving].wall >= MID_RUN, 10, f"{MID_RUN} s of motion")
    error = run.error(run.states[-1].q)
    assert error > 1e-2, f"the run is already near convergence (max |r_i| {error:.3g}): no fault mid-run"


@pytest.fixture
def fault_graph(graph, tmp_path):
    run = FaultGraph(graph, tmp_path)
    try:
        yield run
    finally:
        run.close()


def test_kill_9_of_the_controller_stops_the_robot_and_a_restart_converges(fault_graph):
    run = fault_graph
    run.start_example()
    _mid_run(run)
    killed = run.kill("kinematic_controller")
    run.wait(lambda: run.commands and time.monotonic() - run.commands[-1].wall > 0.3, 5, "the commands to stop")
    last_command = run.commands[-1].wall
    run.wait(lambda: _first(run.states, lambda s: s.wall > last_command and not np.any(s.qd)) is not None, 5, "stop")
    stopped = _first(run.states, lambda s: s.wall > last_command and not np.any(s.qd))
    time_to_stop = run.states[stopped].wall - last_command
    assert time_to_stop <= STOP_BOUND, f"the robot stopped {time_to_stop:.3f} s after the last command"
    # It stays stopped while no controller runs (the sim's hold).
    run.graph.spin_for(1.0)
    held = run.states[stopped:]
    drift = max(float(np.max(np.abs(s.q - held[0].q))) for s in held)
    assert drift == 0.0 and all(not np.any(s.qd) for s in held), f"moved {drift:.3g} rad while no controller ran"
    status = run.diagnostics["robot_sim"][-1]
    assert status["watchdog_tripped"] == "True" and int(status["watchdog_trips"]) >= 1, status

    restarted = time.monotonic()
    run.start("kinematic_controller")
    first = run.wait(lambda: run.commands[-1].wall > restarted, 30, "a command from the restarted controller")
    converge = run.converge()
    run.graph.spin_for(0.3)
    assert run.error(run.states[-1].q) < 1e-3, "it did not stay converged"
    run.assert_states_valid()
    assert all(code is None for code in run.alive().values()), run.alive()
    outage = first + (restarted - last_command)
    print(
        f"controller kill -9: robot stopped {time_to_stop * 1e3:.0f} ms after the last command "
        f"(command_timeout {COMMAND_TIMEOUT} s); restarted controller's first command {first:.2f} s after its start, "
        f"converged {converge:.2f} s after that command; commands lost: {outage / DT:.0f} cycles of {DT} s "
        f"({outage:.2f} s without commands, {restarted - killed:.2f} s of it dead)"
    )


@pytest.mark.parametrize("output_interface", ["velocity", "position"])
def test_kill_9_of_robot_sim_and_a_restart_the_controller_starts_over_on_the_new_states(
    graph, tmp_path, output_interface
):
    """After the sim's restart (back at q_0), the controller's first command is built on a
    state of the new stream, not on the last one it had: the velocity command is the law's
    at a new state, the position command is a new state plus at most one step at the
    velocity limits. Then the run converges again."""
    run = FaultGraph(graph, tmp_path, output_interface=output_interface)
    try:
        run.start_example()
        _mid_run(run)
        killed = run.kill("robot_sim")
        run.wait(lambda: time.monotonic() - killed > 1.0, 2, "a second without the sim")
        old_q = run.states[-1].q
        # No state, no command: the controller answers states only.
        late = [c for c in run.commands if c.wall > killed + 0.3]
        assert not late, f"{len(late)} commands more than 0.3 s after robot_sim died"
        restarted = time.monotonic()
        run.start("robot_sim")
        # The restarted sim is at q_0 (initial_positions: the robot's own) until its first command
        # comes, so that command must be built on q_0, whichever of its states the controller (or
        # the monitor, whose subscription may match later) heard first.
        q0 = run.states[0].q
        run.wait(lambda: _first(run.commands, lambda c: c.wall > restarted) is not None, 30, "a new command")
        first = _first(run.commands, lambda c: c.wall > restarted)
        command = run.commands[first].values
        if output_interface == "velocity":
            # The law at q_0 gives this command; at the last old state it gives another.
            distance = float(np.max(np.abs(command - run.law_command(q0))))
            assert distance < 1e-9, f"the first command after the restart is not the law's at q_0 (off by {distance})"
            assert np.max(np.abs(command - run.law_command(old_q))) > 1e-3
        else:
            # q_d = q_0 + u dt: within one step at the velocity limits of q_0.
            reach = KR5.velocity_limit * DT + 1e-9
            assert np.all(np.abs(command - q0) <= reach), (
                f"the first position command after the restart, {command.round(3).tolist()}, is not within one "
                f"step of q_0 = {q0.round(3).tolist()} (the old q {old_q.round(3).tolist()})"
            )
        run.wait(lambda: run.states[-1].wall > restarted, 30, "the monitor to hear the restarted sim")
        old = _first(run.states, lambda s: s.wall > restarted)
        heard = run.states[old].q
        assert np.array_equal(heard, q0) or run.states[old].wall > run.commands[first].wall, (
            "a moved sim before a command"
        )
        converge = run.converge()
        run.assert_states_valid()
        recovered = run.states[old].wall - killed
        print(
            f"robot_sim kill -9 ({output_interface}): new states heard {recovered:.2f} s after the kill, the first "
            f"command {run.commands[first].wall - restarted:.2f} s after the restart, built on the new q_0; "
            f"converged {converge:.2f} s later"
        )
    finally:
        run.close()


def test_kill_9_of_the_publisher_holds_the_last_reference_and_bag_repair_recovers_the_recording(fault_graph, tmp_path):
    """The controller holds the last reference sample of a stream that stops (its policy in wall
    time), so the robot goes on converging to the same pose: every command is the law's at a
    state towards that pose (no jump); a
    publisher restarted with the same target changes nothing. bag_record, recording the run,
    is killed too: bag_repair recovers all but the last flush period."""
    run = fault_graph
    bag = tmp_path / "bag"
    run.start("robot_sim")
    run.wait(lambda: run.states, 30, "joint_states from robot_sim")
    run.target = trajectory_for(EXAMPLE, KR5, run.states[0].q).sample(0.0)
    run.start("bag_record", ros_args(output=str(bag), topics="[joint_states]", flush_period=0.5))
    run.start("kinematic_controller")
    run.start(EXAMPLE.publisher)
    run.wait(lambda: run.moving(), 30, "the robot to move")
    _mid_run(run)
    run.kill(EXAMPLE.publisher)
    killed = time.monotonic()
    # The robot keeps converging on the held reference: commands keep coming, with no jump.
    converge = run.converge()
    after = [c for c in run.commands if c.wall > killed]
    gaps = np.diff([c.wall for c in after])
    assert len(after) > 50 and float(np.max(gaps)) < 0.5, "the commands stopped when the reference stream did"
    # Each command in the second after the kill is the law's command at a state the sim had
    # just published, towards the same target: the last reference held, so nothing jumps.
    walls = np.array([state.wall for state in run.states])
    checked = [c for c in after if c.wall < killed + 1.0]
    worst = 0.0
    for command in checked:
        recent = run.states[
            max(int(np.searchsorted(walls, command.wall)) - 10, 0) : int(np.searchsorted(walls, command.wall))
        ]
        worst = max(worst, min(float(np.max(np.abs(command.values - run.law_command(s.q)))) for s in recent))
    assert worst < 1e-9, f"a command after the kill is not the law's towards the held target (off by {worst:.3g})"

    # bag_record, killed mid-recording: all but the last flush period comes back.
    recorded_until = len(run.states)
    run.kill("bag_record")
    repaired = tmp_path / "repaired"
    from graph_tools.recording import bag_repair

    assert bag_repair.main([str(bag), str(repaired)]) == 0
    with AnyReader([repaired], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        stamps = [reader.deserialize(d, c.msgtype).header.stamp for c, _, d in reader.messages()]
    recovered = {s.sec * 1_000_000_000 + s.nanosec for s in stamps}
    heard = [s.stamp for s in run.states[:recorded_until]]
    first_recorded = min(recovered)
    expected = [stamp for stamp in heard if stamp >= first_recorded]
    lost = len(set(expected) - recovered)
    # flush_period 0.5 s at 100 states/s: at most ~50 states, plus the ones in flight (x2 margin).
    assert lost <= 100, f"bag_repair recovered {len(recovered)} states, {lost} of those heard lost"

    # A publisher restarted with the same target, as an absolute pose: nothing moves.
    import pinocchio as pin

    rpy = pin.rpy.matrixToRpy(run.target.rotation).tolist()
    restarted = time.monotonic()
    run.start(
        EXAMPLE.publisher,
        ros_args(robot="kuka_kr5", position=run.target.position.tolist(), orientation_rpy=rpy),
    )
    run.graph.spin_for(3.0)
    assert run.error(run.states[-1].q) < 1e-3
    since = [s for s in run.states if s.wall > restarted]
    assert max(float(np.max(np.abs(s.qd))) for s in since) < 0.05, "the robot moved on the restarted publisher"
    run.assert_states_valid()
    print(
        f"publisher kill -9: commands went on (largest gap {float(np.max(gaps)) * 1e3:.0f} ms), converged "
        f"{converge:.2f} s after the kill on the held reference ({len(checked)} commands checked: the law's at a "
        f"recent state, off by <= {worst:.1e}); bag_record kill -9: "
        f"{len(recovered)} states recovered, {lost} of those heard lost (flush_period 0.5 s)"
    )
