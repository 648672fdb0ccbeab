"""robot_sim's log, read from the real executable (issue 11, point 5): its transitions at info
(interface switch, watchdog trip and clear, accepted parameter changes), a refused command
once per reason, and per-step lines under `--ros-args --log-level debug`."""

from __future__ import annotations

import time
from pathlib import Path

import pytest
from processes import logs, running
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from ros_adapters.node_logging import RefusalLog

pytestmark = pytest.mark.process

BAD_REPEATS = 5


def _wait_for_line(graph, log: Path, text: str, timeout: float = 10.0) -> None:
    graph.spin_until(lambda: text in log.read_text(errors="replace"), timeout, f"'{text}' in {log.name}")


def test_robot_sim_logs_its_transitions_once_and_its_steps_at_debug(graph, tmp_path):
    arguments = ["--ros-args", "--log-level", "debug", "-p", "command_timeout:=0.1"]
    with running({"robot_sim": arguments}, tmp_path) as processes:
        log = processes["robot_sim"].log_path
        probe = graph.node("probe")
        states: list[JointState] = []
        probe.create_subscription(JointState, "joint_states", states.append, 100)
        velocity = probe.create_publisher(Float64MultiArray, "velocity_commands", 10)
        position = probe.create_publisher(Float64MultiArray, "position_commands", 10)
        try:
            graph.spin_until(
                lambda: states and velocity.get_subscription_count() and position.get_subscription_count(),
                30,
                "robot_sim's state and its command subscriptions",
            )
            # The probe can see the sim's subscription before the sim has matched the probe's
            # publisher, and a command sent in between is lost: repeat it until the sim logs
            # its refusal, then send the rest, so at least BAD_REPEATS reach it.
            sent = 0
            deadline = time.monotonic() + 10.0
            while "velocity command has 0 values" not in log.read_text(errors="replace"):
                assert time.monotonic() < deadline, "robot_sim never logged the refused empty command"
                velocity.publish(Float64MultiArray(data=[]))
                sent += 1
                graph.spin_for(0.05)
            for _ in range(BAD_REPEATS):
                velocity.publish(Float64MultiArray(data=[]))
                sent += 1
            stream_end = time.monotonic() + 0.3
            while time.monotonic() < stream_end:
                velocity.publish(Float64MultiArray(data=[0.1] * 6))
                graph.spin_for(0.01)
            _wait_for_line(graph, log, "the watchdog stops the robot")
            position.publish(Float64MultiArray(data=list(states[-1].position)))
            _wait_for_line(graph, log, "watchdog cleared by a position command")

            client = probe.create_client(SetParameters, "/robot_sim/set_parameters")
            graph.spin_until(client.service_is_ready, 10, "robot_sim's set_parameters service")
            value = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=0.2)
            request = SetParameters.Request(parameters=[Parameter(name="command_timeout", value=value)])
            future = client.call_async(request)
            graph.spin_until(future.done, 10, "the parameter set")
            assert future.result().results[0].successful
            _wait_for_line(graph, log, "parameter command_timeout: 0.1 -> 0.2")
        except AssertionError as failure:
            raise AssertionError(f"{failure}\n{logs(tmp_path)}") from None
    lines = log.read_text(errors="replace").splitlines()

    def ours(level: str, text: str) -> list[str]:
        return [line for line in lines if f"[{level}]" in line and "[robot_sim]" in line and text in line]

    steps = ours("DEBUG", "t = ")
    assert len(steps) > 10, f"{len(steps)} per-step debug lines"
    refused = ours("WARN", "command refused: velocity: velocity command has 0 values")
    assert len(refused) == 1, f"{sent} identical bad commands logged {len(refused)} times"
    assert len(ours("INFO", "interface: velocity -> position")) == 1
    assert len(ours("WARN", "the watchdog stops the robot")) == 1
    assert len(ours("INFO", "watchdog cleared by a position command")) == 1
    assert len(ours("INFO", "parameter command_timeout: 0.1 -> 0.2")) == 1
    print(f"{len(steps)} debug step lines, 1 refusal line for {sent} refused commands")


def test_a_refusal_reason_is_logged_once_then_every_repeat_period_and_floods_are_capped():
    log = RefusalLog(repeat_period=10.0, remembered=3, burst=4)
    assert log.line("a", now=0.0) == "a"
    assert [log.line("a", now=t) for t in (0.1, 5.0, 9.9)] == [None, None, None]
    assert log.line("a", now=10.0) == "a (again, 4 times in 10 s)"
    assert log.line("b", now=11.0) == "b" and log.line("b", now=11.5) is None
    # A flood of distinct reasons: at most `burst` lines in a second, and only 3 remembered.
    lines = [log.line(f"flood {i}", now=20.0 + i * 0.01) for i in range(100)]
    assert sum(line is not None for line in lines) == 4
    assert len(log) == 3
    assert log.line("flood 99", now=30.0) == "flood 99"  # not remembered when dropped: logged when it comes again
