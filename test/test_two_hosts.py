"""The graph across two hosts, made on this machine of two network namespaces joined by a veth
pair (10.231.0.1/24 and .2): robot_sim in one, kinematic_controller and the publisher in the
other, every process with ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET and
FASTDDS_BUILTIN_TRANSPORTS=UDPv4 (the namespaces share /dev/shm, so shared memory must be
off; see the README, "Two hosts"). Nothing leaves the two namespaces: they hold only lo and the
veth pair, and both are deleted at the end, whatever happened.

1. Example 1 converges across the link.
2. A network partition: the sim restarted (a second run from q_0), the link cut for 2 s
   0.6 s into the motion, then restored: the robot stops within command_timeout, resumes,
   converges.

Needs root (`ip netns add`); skipped with the reason otherwise.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from control_core.model.robot_model import Kinematics, RobotModel
from graph_tools.examples import EXAMPLES, controller_for, trajectory_for
from graph_tools.processes import find_executable, ros_args

#: serial: the robot must stop within STOP_BOUND of the partition, in wall time.
pytestmark = [pytest.mark.process, pytest.mark.serial]

EXAMPLE = EXAMPLES["example1_linear"]
KR5 = RobotModel.shipped("kuka_kr5")
N = KR5.nq
COMMAND_TIMEOUT = 0.1  # [s] robot_sim's default
#: The watchdog trips on the first step more than command_timeout after the last command that
#: crossed the link; 0.5 s more covers timer jitter and delivery on a loaded 2-core machine.
STOP_BOUND = COMMAND_TIMEOUT + 0.5
PARTITION = 2.0  # [s]
TAG = str(os.getpid())[-7:]
SIM_HOST, CONTROL_HOST = f"kc{TAG}s", f"kc{TAG}c"  # namespace names; interface names <= 15 characters
SIM_LINK, CONTROL_LINK = f"kcv{TAG}s", f"kcv{TAG}c"
ADDRESSES = {SIM_HOST: ("10.231.0.1/24", SIM_LINK), CONTROL_HOST: ("10.231.0.2/24", CONTROL_LINK)}
ENVIRONMENT = {
    "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET",
    "FASTDDS_BUILTIN_TRANSPORTS": "UDPv4",
    "PYTHONUNBUFFERED": "1",
    "RCUTILS_COLORIZED_OUTPUT": "0",
}


def ip(*arguments: str) -> None:
    subprocess.run(["ip", *arguments], check=True, capture_output=True, text=True, timeout=10)


@pytest.fixture
def two_hosts():
    """Two network namespaces joined by a veth pair, links up, multicast on; deleted after."""
    if os.geteuid() != 0 or shutil.which("ip") is None:
        pytest.skip("needs root and iproute2 to make network namespaces (ip netns add)")
    try:
        ip("netns", "add", SIM_HOST)
    except subprocess.CalledProcessError as error:
        pytest.skip(f"cannot make a network namespace here: {error.stderr.strip()}")
    try:
        ip("netns", "add", CONTROL_HOST)
        ip("link", "add", SIM_LINK, "type", "veth", "peer", "name", CONTROL_LINK)
        for host, (address, link) in ADDRESSES.items():
            ip("link", "set", link, "netns", host)
            ip("-n", host, "addr", "add", address, "dev", link)
            ip("-n", host, "link", "set", link, "up", "multicast", "on")
            ip("-n", host, "link", "set", "lo", "up")
        yield
    finally:
        for host in ADDRESSES:  # deleting a namespace deletes its end of the veth pair, and the pair
            subprocess.run(["ip", "netns", "del", host], capture_output=True, timeout=10)


class Host:
    """Processes started inside one namespace, output to log files; all killed by `close()`."""

    def __init__(self, name: str, log_directory: Path) -> None:
        self.name = name
        self.log_directory = log_directory
        self.processes: dict[str, subprocess.Popen] = {}
        self.everything: list[subprocess.Popen] = []

    def start(self, executable: str, arguments: list[str], **popen: object) -> subprocess.Popen:
        if "stdout" not in popen:
            log = self.log_directory / f"{len(self.everything):02d}_{self.name}_{Path(executable).name}.log"
            popen["stdout"] = open(log, "wb")  # noqa: SIM115 - closed with the process
            popen["stderr"] = subprocess.STDOUT
        command = ["ip", "netns", "exec", self.name, executable, *arguments]  # ip execs: the pid is the program's
        process = subprocess.Popen(command, env=dict(os.environ, **ENVIRONMENT), stdin=subprocess.DEVNULL, **popen)
        self.processes[Path(executable).name] = process
        self.everything.append(process)
        return process

    def node(self, name: str, arguments: list[str]) -> subprocess.Popen:
        return self.start(str(find_executable(name)), arguments)

    def kill(self, name: str) -> None:
        process = self.processes.pop(name)
        process.send_signal(signal.SIGKILL)
        process.wait(timeout=10)

    def close(self) -> None:
        for process in self.everything:
            if process.poll() is None:
                process.send_signal(signal.SIGINT)
        deadline = time.monotonic() + 5.0
        for process in self.everything:
            try:
                process.wait(timeout=max(deadline - time.monotonic(), 0.1))
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()


class Monitor:
    """test/netns_monitor.py in the sim's namespace; its lines parsed into states and commands."""

    def __init__(self, host: Host) -> None:
        self.states: list[tuple[float, int, np.ndarray, np.ndarray]] = []  # wall, stamp, q, qd
        self.commands: list[tuple[float, np.ndarray]] = []
        self.process = host.start(
            sys.executable, [str(Path(__file__).with_name("netns_monitor.py"))], stdout=subprocess.PIPE, text=True
        )
        self.thread = threading.Thread(target=self._read, daemon=True)
        self.thread.start()

    def _read(self) -> None:
        for line in self.process.stdout:
            kind, *fields = line.split()
            if kind == "S" and len(fields) == 2 + 2 * N:
                values = np.array([float(v) for v in fields[2:]])
                self.states.append((float(fields[0]), int(fields[1]), values[:N], values[N:]))
            elif kind == "C" and len(fields) == 1 + N:
                self.commands.append((float(fields[0]), np.array([float(v) for v in fields[1:]])))


def _wait(condition, timeout: float, what: str, logs) -> float:
    start = time.monotonic()
    while not condition():
        if time.monotonic() - start > timeout:
            raise AssertionError(f"timed out after {timeout} s waiting for {what}\n{logs()}")
        time.sleep(0.02)
    return time.monotonic() - start


def test_example_1_across_two_hosts_converges_and_survives_a_2_s_partition(two_hosts, tmp_path):
    sim_host, control_host = Host(SIM_HOST, tmp_path), Host(CONTROL_HOST, tmp_path)

    def logs() -> str:
        return "\n".join(
            f"--- {path.name}\n{path.read_text(errors='replace')[-2000:]}" for path in sorted(tmp_path.glob("*.log"))
        )

    try:
        monitor = Monitor(sim_host)
        sim_arguments = ros_args(mode="realtime", command_timeout=COMMAND_TIMEOUT, **EXAMPLE.sim)
        sim_host.node("robot_sim", sim_arguments)
        _wait(lambda: monitor.states, 30, "joint_states in the sim's namespace", logs)
        q0 = monitor.states[0][2]
        task = controller_for(EXAMPLE, KR5, KR5.initial_positions).law.task
        target = trajectory_for(EXAMPLE, KR5, q0).sample(0.0)
        kinematics = Kinematics(KR5)

        def error(q: np.ndarray) -> float:
            kinematics.update(q)
            return float(np.max(np.abs(task.evaluate(kinematics, target).value)))

        def converged() -> bool:
            return error(monitor.states[-1][2]) < 1e-3

        control_host.node("kinematic_controller", ros_args(**EXAMPLE.controller))
        control_host.node(EXAMPLE.publisher, ros_args(**EXAMPLE.publisher_parameters))
        _wait(lambda: any(np.any(s[3]) for s in monitor.states[-3:]), 60, "the robot to move (across the link)", logs)
        _wait(converged, 30, "every |r_i| < 1e-3", logs)
        time.sleep(0.5)
        states = list(monitor.states)
        assert converged(), "it did not stay converged"
        moving = next(i for i, s in enumerate(states) if np.any(s[3]))
        settled = max(i for i, s in enumerate(states) if error(s[2]) >= 1e-3) + 1
        settle_time = (states[settled][1] - states[moving][1]) * 1e-9
        assert settle_time <= 5.0, f"every |r_i| < 1e-3 only {settle_time:.2f} s after the robot started moving"

        # The partition, in a second run: the sim restarted at q_0. The sim's stamps (time.time) tell
        # runs and phases apart: the monitor may take a state late, after a backlog of old ones.
        # The controller is restarted only once the monitor hears the new sim (each discovers it
        # on its own time, 0.3-3 s), so the monitor sees the second run from its start.
        sim_host.kill("robot_sim")
        control_host.kill("kinematic_controller")
        restarted = time.time_ns()
        sim_host.node("robot_sim", sim_arguments)
        _wait(lambda: any(s[1] > restarted for s in monitor.states[-3:]), 60, "the restarted sim's states", logs)
        second = next(i for i, s in enumerate(monitor.states) if s[1] > restarted)
        assert np.array_equal(monitor.states[second][2], q0), "the restarted sim is not at q_0"
        control_host.node("kinematic_controller", ros_args(**EXAMPLE.controller))
        _wait(lambda: any(s[1] > restarted and np.any(s[3]) for s in monitor.states[-3:]), 60, "the second run", logs)
        moved = next(i for i in range(second, len(monitor.states)) if np.any(monitor.states[i][3]))
        _wait(lambda: monitor.states[-1][1] - monitor.states[moved][1] >= 0.6e9, 10, "0.6 s of motion", logs)
        assert error(monitor.states[-1][2]) > 1e-2, "the second run is nearly converged already"
        ip("-n", SIM_HOST, "link", "set", SIM_LINK, "down")
        cut, cut_wall = time.time_ns(), time.monotonic()
        time.sleep(PARTITION)
        ip("-n", SIM_HOST, "link", "set", SIM_LINK, "up")
        restored, restored_wall = time.time_ns(), time.monotonic()
        resume = _wait(
            lambda: any(s[1] > restored and np.any(s[3]) for s in monitor.states[-3:]), 30, "motion again", logs
        )
        recover = _wait(converged, 30, "every |r_i| < 1e-3 after the partition", logs)
        states = list(monitor.states)
        during = [s for s in states if cut < s[1] < restored]
        stopped = next((s for s in during if not np.any(s[3])), None)
        assert stopped is not None, "the robot never stopped during the partition"
        time_to_stop = (stopped[1] - cut) * 1e-9
        assert time_to_stop <= STOP_BOUND, f"the robot stopped {time_to_stop:.3f} s after the link was cut"
        held = [s for s in during if s[1] > stopped[1]]
        assert held and all(not np.any(s[3]) for s in held), "the robot moved while the link was down"
        commands_during = [c for c in monitor.commands if cut_wall + 0.05 < c[0] < restored_wall]
        # The robot converged, so commands reached the sim; the monitor's own subscription to the
        # controller (across the link) can rediscover later than the sim's, so wait for it to hear one.
        _wait(lambda: any(c[0] > restored_wall for c in monitor.commands), 15, "a command seen after the cut", logs)
        first_after = next(c for c in monitor.commands if c[0] > restored_wall)
        q = np.array([s[2] for s in states])
        assert np.all(np.isfinite(q)) and np.all(q >= KR5.lower) and np.all(q <= KR5.upper)
        assert np.all(np.abs(np.array([s[3] for s in states])) <= KR5.velocity_limit + 1e-9)
        assert all(p.poll() is None for p in [*sim_host.processes.values(), *control_host.processes.values()])
    finally:
        sim_host.close()
        control_host.close()
    print(
        f"two hosts: every |r_i| < 1e-3 {settle_time:.2f} s after the robot started moving; partition of {PARTITION} s "
        f"0.6 s into a second run: stopped {time_to_stop * 1e3:.0f} ms after the cut, {len(commands_during)} commands "
        f"crossed while it was down, the first command {first_after[0] - restored_wall:.2f} s after the link came up, "
        f"moving again {resume:.2f} s after it, converged {recover:.2f} s after that"
    )
