"""The Example 1 graph as processes that a test can kill -9 and restart one by one, watched
by a monitor node in the test's own graph (states, commands, /diagnostics)."""

from __future__ import annotations

import os
import signal
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from control_core.control.outputs import limit_velocity
from control_core.model.robot_model import Kinematics, RobotModel
from control_core.references.pose_reference import PoseReference
from graph_tools.examples import EXAMPLES, controller_for, trajectory_for
from graph_tools.processes import Process, ros_args, stop
from ros_adapters.messages import time_ns

EXAMPLE = EXAMPLES["example1_linear"]
KR5 = RobotModel.shipped("kuka_kr5")
DT = 0.01
COMMAND_TIMEOUT = 0.1  # [s], robot_sim's default
CONVERGED = 1e-3  # every |r_i| below this


@dataclass
class State:
    wall: float  # [s] monotonic, when the monitor received it
    stamp: int  # [ns] the sim's own stamp
    q: np.ndarray
    qd: np.ndarray


@dataclass
class Command:
    wall: float
    values: np.ndarray


@dataclass
class FaultGraph:
    """The three executables of Example 1 (and others) as processes; each can be killed and
    restarted. Every process is stopped by `close()`, whatever happened."""

    graph: object
    log_directory: Path
    output_interface: str = "velocity"
    environment: dict[str, str] = field(default_factory=dict)
    processes: dict[str, Process] = field(default_factory=dict)
    everything: list[Process] = field(default_factory=list)
    states: list[State] = field(default_factory=list)
    commands: list[Command] = field(default_factory=list)
    diagnostics: dict[str, list[dict[str, str]]] = field(default_factory=dict)
    starts: int = 0

    def __post_init__(self) -> None:
        self.kinematics = Kinematics(KR5)
        self.law = controller_for(EXAMPLE, KR5, KR5.initial_positions).law
        monitor = self.graph.node("fault_monitor")
        monitor.create_subscription(JointState, "joint_states", self._on_state, 1000)
        monitor.create_subscription(
            Float64MultiArray,
            f"{self.output_interface}_commands",
            lambda m: self.commands.append(Command(time.monotonic(), np.array(m.data))),
            1000,
        )
        monitor.create_subscription(DiagnosticArray, "/diagnostics", self._on_diagnostics, 100)
        self.target: PoseReference | None = None

    def _on_state(self, message: JointState) -> None:
        self.states.append(
            State(
                time.monotonic(), time_ns(message.header.stamp), np.array(message.position), np.array(message.velocity)
            )
        )

    def _on_diagnostics(self, message: DiagnosticArray) -> None:
        for status in message.status:
            self.diagnostics.setdefault(status.name, []).append({kv.key: kv.value for kv in status.values})

    # Processes ------------------------------------------------------------------------------
    def arguments(self, name: str, **extra: object) -> list[str]:
        parameters = {
            "robot_sim": {"mode": "realtime", **EXAMPLE.sim},
            "kinematic_controller": {"output_interface": self.output_interface, **EXAMPLE.controller},
            EXAMPLE.publisher: EXAMPLE.publisher_parameters,
        }.get(name, {})
        return ros_args(**{**parameters, **extra})

    def start(self, name: str, arguments: list[str] | None = None) -> Process:
        self.starts += 1
        directory = self.log_directory / f"{self.starts:02d}_{name}"
        directory.mkdir(parents=True)
        saved = {key: os.environ.get(key) for key in self.environment}
        os.environ.update(self.environment)
        try:
            process = Process(name, self.arguments(name) if arguments is None else arguments, directory)
        finally:
            for key, value in saved.items():
                if value is None:
                    os.environ.pop(key, None)
                else:
                    os.environ[key] = value
        self.processes[name] = process
        self.everything.append(process)
        return process

    def kill(self, name: str) -> float:
        """SIGKILL and reap; the monotonic time of the kill."""
        process = self.processes.pop(name)
        killed = time.monotonic()
        os.kill(process.popen.pid, signal.SIGKILL)
        process.popen.wait(timeout=10)
        assert process.popen.returncode == -signal.SIGKILL
        return killed

    def close(self) -> list[str]:
        return stop(self.everything, wait=5.0)

    def alive(self) -> dict[str, int | None]:
        return {name: process.exited() for name, process in self.processes.items()}

    def logs(self) -> str:
        return "\n".join(
            f"--- {path.parent.name}\n{path.read_text(errors='replace')[-2500:]}"
            for path in sorted(self.log_directory.glob("*/*.log"))
        )

    # Waiting ----------------------------------------------------------------------------------
    def wait(self, condition, timeout: float, what: str) -> float:
        try:
            return self.graph.spin_until(condition, timeout, what)
        except AssertionError as failure:
            raise AssertionError(f"{failure}; alive: {self.alive()}\n{self.logs()}") from None

    def start_example(self) -> None:
        """The sim, then (once its states are heard) the controller and the publisher; returns
        when the robot moves."""
        self.start("robot_sim")
        self.wait(lambda: self.states, 30, "joint_states from robot_sim")
        self.target = trajectory_for(EXAMPLE, KR5, self.states[0].q).sample(0.0)
        self.start("kinematic_controller")
        self.start(EXAMPLE.publisher)
        self.wait(lambda: self.moving(), 30, "the robot to move")
        # The monitor discovers the controller on its own time (up to ~3 s): faults that wait for
        # the commands to stop need it to have heard them start.
        self.wait(lambda: self.commands, 30, "the controller's commands at the monitor")

    def moving(self, since: int = 0) -> bool:
        return any(np.any(state.qd != 0.0) for state in self.states[max(since, len(self.states) - 3) :])

    def error(self, q: np.ndarray) -> float:
        """max |r_i| of Example 1's task at q towards its target (the monitor's own evaluation)."""
        self.kinematics.update(q)
        return float(np.max(np.abs(self.law.task.evaluate(self.kinematics, self.target).value)))

    def law_command(self, q: np.ndarray) -> np.ndarray:
        """The velocity command Example 1's law gives at q (with the controller's velocity limit)."""
        self.kinematics.update(q)
        u = self.law.compute(self.kinematics, self.target).command
        return limit_velocity(u, KR5.velocity_limit)[0]

    def converge(self, timeout: float = 20.0) -> float:
        """Waits until every |r_i| < 1e-3 at the latest state; the wait [s]."""
        return self.wait(lambda: self.states and self.error(self.states[-1].q) < CONVERGED, timeout, "|r_i| < 1e-3")

    def assert_states_valid(self) -> None:
        """No NaN and no position or velocity beyond the URDF limits in any state heard."""
        q = np.array([s.q for s in self.states])
        qd = np.array([s.qd for s in self.states])
        assert np.all(np.isfinite(q)) and np.all(np.isfinite(qd)), "a NaN or inf in joint_states"
        assert np.all(q >= KR5.lower - 1e-12) and np.all(q <= KR5.upper + 1e-12), "a position beyond its limits"
        assert np.all(np.abs(qd) <= KR5.velocity_limit + 1e-9), "a velocity beyond its limit"
        values = np.array([c.values for c in self.commands]) if self.commands else np.zeros((0, KR5.nq))
        assert np.all(np.isfinite(values)), "a NaN or inf in a command"
