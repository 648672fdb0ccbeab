"""robot_sim's watchdog in real time, in-process: a command stream that stops trips it within
command_timeout plus a few steps, the robot stops within one step and holds, /diagnostics
says so, and the next valid command clears it; on every command interface it watches
(velocity and effort by default; position and pose when `watchdog_interfaces` names them)."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from control_core.model.dynamics import RigidBodyDynamics
from control_core.model.robot_model import Kinematics, RobotModel
from control_core.references.pose_reference import PoseReference
from robot_sim.node import RobotSimNode
from ros_adapters.messages import pose_stamped, time_ns

#: serial: the trip is judged within a few periods of wall time, the hold by its count of states.
pytestmark = pytest.mark.serial

COMMAND_TIMEOUT = 0.1  # [s]
DT = 0.01  # [s], the sim's step and the command period
STREAM = 0.3  # [s] of commands before the stream stops
#: The trip comes on the first step more than COMMAND_TIMEOUT after the last command: allow
#: a few steps of timer jitter on this 2-core machine.
TRIP_BOUND = COMMAND_TIMEOUT + 5 * DT
HOLD = 0.5  # [s] the hold is watched for
DRIFT = 5e-3  # [rad] allowed over HOLD

PLANAR = RobotModel.shipped("two_link_planar")
KR5 = RobotModel.shipped("kuka_kr5")
PLANAR_GRAVITY = RigidBodyDynamics(PLANAR).gravity


def _array(values: np.ndarray) -> Float64MultiArray:
    return Float64MultiArray(data=[float(v) for v in values])


def _kr5_pose_along(rate: np.ndarray) -> Callable[[float, np.ndarray, np.ndarray], PoseStamped]:
    """The end-effector pose at q_0 + rate t: a reachable pose that moves, as PoseStamped in base_link."""
    kinematics = Kinematics(KR5)
    frame = KR5.frame_id(KR5.default_end_effector)

    def command(t: float, q0: np.ndarray, q: np.ndarray) -> PoseStamped:
        kinematics.update(q0 + rate * t)
        pose = kinematics.pose(frame)
        return pose_stamped(PoseReference(pose.position, pose.rotation), 0, KR5.base_frame)

    return command


@dataclass(frozen=True)
class Case:
    """One command interface: the topic, the sim's parameters and the command at time t
    [s] since the stream started, from the start q_0 and the latest measured q."""

    interface: str
    topic: str
    message_type: type
    robot: str
    command: Callable[[float, np.ndarray, np.ndarray], object]
    #: Zero-order hold of the last command keeps the robot moving until the trip (velocity,
    #: effort); a position target is reached and held before it.
    moves_until_trip: bool
    #: The sim's watchdog_interfaces; None: its default (velocity and effort).
    watchdog_interfaces: list[str] | None = None


CASES = [
    Case(
        "velocity",
        "velocity_commands",
        Float64MultiArray,
        "two_link_planar",
        lambda t, q0, q: _array([1.0, -1.0]),
        True,
    ),
    # A target that moves at 1 rad/s: the robot is moving while the stream lasts.
    Case(
        "position",
        "position_commands",
        Float64MultiArray,
        "two_link_planar",
        lambda t, q0, q: _array(q0 + np.array([1.0, -1.0]) * t),
        False,
        ["position"],
    ),
    # Gravity torque at the measured q plus a push: the arm accelerates while the stream lasts.
    Case(
        "effort",
        "effort_commands",
        Float64MultiArray,
        "two_link_planar",
        lambda t, q0, q: _array(PLANAR_GRAVITY(q) + np.array([2.0, -1.0])),
        True,
    ),
    Case(
        "pose",
        "pose_command",
        PoseStamped,
        "kuka_kr5",
        _kr5_pose_along(np.array([0.5, 0.3, -0.3, 0.0, 0.5, 0.0])),
        False,
        ["velocity", "pose"],
    ),
]


@pytest.mark.parametrize("case", CASES, ids=[case.interface for case in CASES])
def test_watchdog_trips_stops_holds_and_clears(graph, case):
    watchdog = {} if case.watchdog_interfaces is None else {"watchdog_interfaces": case.watchdog_interfaces}
    sim = graph.add(RobotSimNode, mode="realtime", dt=DT, command_timeout=COMMAND_TIMEOUT, robot=case.robot, **watchdog)
    trips: list[tuple[float, int, np.ndarray]] = []  # (monotonic, ROS clock ns, q) at each trip
    expire = sim.sim.expire

    def recorded_expire() -> None:
        trips.append((time.monotonic(), sim.get_clock().now().nanoseconds, sim.sim.q.copy()))
        expire()

    sim.sim.expire = recorded_expire  # the sim's own watchdog calls it; timed here, not changed

    states: list[tuple[int, np.ndarray, np.ndarray]] = []
    statuses: list[tuple[int, DiagnosticStatus]] = []
    probe = graph.node("probe")
    probe.create_subscription(
        JointState,
        "joint_states",
        lambda m: states.append((time_ns(m.header.stamp), np.array(m.position), np.array(m.velocity))),
        1000,
    )
    probe.create_subscription(
        DiagnosticArray,
        "/diagnostics",
        lambda m: statuses.extend((time_ns(m.header.stamp), s) for s in m.status if s.name == "robot_sim"),
        100,
    )
    publisher = probe.create_publisher(case.message_type, case.topic, 10)
    graph.spin_until(lambda: publisher.get_subscription_count() > 0, 10, f"robot_sim subscribed to {case.topic}")
    graph.spin_until(lambda: states, 10, "joint_states from robot_sim")
    q0 = states[-1][1]
    started = time.monotonic()
    sent = {"last": 0.0, "count": 0, "on": True}

    def send() -> None:
        if sent["on"]:
            publisher.publish(case.command(time.monotonic() - started, q0, states[-1][1]))
            sent["last"] = time.monotonic()
            sent["count"] += 1

    send()
    probe.create_timer(DT, send)
    graph.spin_until(lambda: time.monotonic() - started >= STREAM, STREAM + 5, f"{STREAM} s of commands")
    sent["on"] = False
    stopped, last_sent = len(states), sent["last"]

    # The stream moved the robot and kept the watchdog quiet.
    assert sim.sim.interface.value == case.interface
    assert not trips, f"the watchdog tripped while {sent['count']} commands came at {1 / DT:.0f} Hz"
    moved = np.max(np.abs(states[-1][1] - q0))
    assert moved > 0.05, f"the robot moved only {moved:.3g} rad in {STREAM} s of {case.interface} commands"
    speed = max(np.max(np.abs(velocity)) for _, _, velocity in states[stopped - 10 : stopped])
    assert speed > 0.2, f"the robot was not moving when the stream stopped (|qdot| <= {speed:.3g})"

    # The trip: within command_timeout plus a few steps of the last command.
    graph.spin_until(lambda: trips, 2.0, "the watchdog to trip")
    tripped_at, trip_stamp, _ = trips[0]
    delay = tripped_at - last_sent
    assert sim.sim.holding and sim.watchdog_tripped
    assert COMMAND_TIMEOUT < delay <= TRIP_BOUND, f"tripped {delay:.3f} s after the last command"

    # The robot stops within one step: ~zero velocity from the first state published after the
    # trip; then the position holds (the effort interface: by gravity compensation).
    graph.spin_for(HOLD)
    before = [velocity for stamp, _, velocity in states if stamp < trip_stamp][-1]
    if case.moves_until_trip:
        assert np.max(np.abs(before)) > 0.2, f"not moving in the last state before the trip: {before}"
    held = [(q, velocity) for stamp, q, velocity in states if stamp >= trip_stamp]
    assert len(held) >= 0.8 * HOLD / DT, f"only {len(held)} states in {HOLD} s of hold"
    worst_speed = max(np.max(np.abs(velocity)) for _, velocity in held)
    assert worst_speed < 1e-6, f"|qdot| up to {worst_speed:.3g} rad/s after the trip"
    drift = max(np.max(np.abs(q - held[0][0])) for q, _ in held)
    assert drift < DRIFT, f"drifted {drift * 1e3:.2f} mrad in {HOLD} s of hold"

    # /diagnostics: the first status published after the trip says stale input.
    graph.spin_until(lambda: any(stamp >= trip_stamp for stamp, _ in statuses), 2.0, "/diagnostics after the trip")
    status = next(s for stamp, s in statuses if stamp >= trip_stamp)
    values = {kv.key: kv.value for kv in status.values}
    assert status.level == DiagnosticStatus.WARN
    assert "stale input" in status.message and f"no {case.interface} command" in status.message, status.message
    assert values["watchdog_tripped"] == "True"

    # A new valid command clears the hold and the robot moves again.
    resumed = len(states)
    publisher.publish(case.command(time.monotonic() - started, q0, states[-1][1]))
    graph.spin_until(lambda: not sim.sim.holding, 2.0, "a new command to clear the watchdog")
    assert sim.diagnostics.status().level == DiagnosticStatus.OK
    assert {kv.key: kv.value for kv in sim.diagnostics.status().values}["watchdog_tripped"] == "False"
    graph.spin_until(
        lambda: any(np.any(np.abs(velocity) > 1e-3) for _, _, velocity in states[resumed:]),
        2.0,
        "the robot to move after the new command",
    )
    assert sim.sim.counters.rejected == 0
    print(
        f"{case.interface}: tripped {delay * 1e3:.0f} ms after the last command; after the trip "
        f"|qdot| <= {worst_speed:.1e} rad/s, drift {drift * 1e3:.3f} mrad over {HOLD} s"
    )
