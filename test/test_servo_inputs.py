"""kinematic_controller driven as MoveIt Servo's clients drive it: a teleop node publishes
TwistStamped on ~/delta_twist_cmds or JointJog on ~/delta_joint_cmds, in lockstep with robot_sim
(the controller on sim time), so each run is exact and reproducible.

Every figure is measured from the sim's joint_states through pinocchio's own forward
kinematics (not the controller's code): the tool's speed against the commanded one, its
distance from the commanded line, and the sim time from the last command to the stop.
"""

from __future__ import annotations

import itertools

import numpy as np
import pinocchio as pin
import pytest
from geometry_msgs.msg import TwistStamped
from sensor_msgs.msg import JointState
from std_msgs.msg import Int8

from control_core.model.dynamics import RigidBodyDynamics
from control_core.model.robot_model import RobotModel
from ros_adapters.messages import time_msg, time_ns

JointJog = pytest.importorskip("control_msgs.msg").JointJog
from kinematic_controller.node import KinematicControllerNode  # noqa: E402
from robot_sim.node import RobotSimNode  # noqa: E402

NS = 1_000_000_000
WAIT = 60.0  # every wait's bound [s of wall time]; the machine may be loaded
DT = 0.01  # the sim's step [s]
TIMEOUT = 0.1  # incoming_command_timeout's default [s]
#: A KR5 configuration well away from its singularities (sigma_min of J = 0.227).
START = [1.57, -1.2, 0.3, 0.2, 0.8, 0.1]
#: Chiaverini's form: the exact J^+ wherever sigma_min >= damping_threshold, damping only near a
#: singularity; the constant eps = 1e-3 passes sigma^2 / (sigma^2 + eps) = 98 % of the rate along
#: START's weakest direction (sigma_min 0.227) until the feedback makes up the lag.
EXACT = {"singularity_robust": True, "damping": 0.0}


class Teleop:
    """robot_sim (lockstep) + kinematic_controller (sim time) + a teleop node that answers each state
    with the command while `commanding` is set, stamped with that state's time."""

    def __init__(self, graph, start=START, **controller) -> None:
        self.graph = graph
        self.model = RobotModel.shipped("kuka_kr5")
        self.data = self.model.model.createData()
        self.frame = self.model.frame_id("tool0")
        self.states: dict[int, np.ndarray] = {}
        self.latest_ns = -1
        self.statuses: list[int] = []
        self.command: TwistStamped | JointJog | None = None
        self.last_command_ns: int | None = None
        self.until_ns = -1
        node = graph.node("teleop")
        node.create_subscription(JointState, "joint_states", self._on_state, 100)
        node.create_subscription(Int8, "/kinematic_controller/status", lambda m: self.statuses.append(m.data), 100)
        self.twists = node.create_publisher(TwistStamped, "/kinematic_controller/delta_twist_cmds", 10)
        self.jogs = node.create_publisher(JointJog, "/kinematic_controller/delta_joint_cmds", 10)
        self.sim = graph.add(
            RobotSimNode, mode="lockstep", robot="kuka_kr5", publish_tf=False, initial_positions=list(start)
        )
        self.controller = graph.add(KinematicControllerNode, use_sim_time=True, robot="kuka_kr5", **controller)
        # the sim resends its state until answered; the controller answers each stamp once
        graph.spin_until(lambda: self.controller.pending_state is not None, WAIT, "the controller's first state")

    def _on_state(self, message: JointState) -> None:
        stamp = time_ns(message.header.stamp)
        self.states[stamp] = np.array(message.position)
        self.latest_ns = max(self.latest_ns, stamp)
        if self.command is not None and stamp <= self.until_ns:
            self._publish(stamp)

    def _publish(self, stamp: int) -> None:
        self.command.header.stamp = time_msg(stamp)
        (self.twists if isinstance(self.command, TwistStamped) else self.jogs).publish(self.command)
        self.last_command_ns = stamp

    def stream(self, command: TwistStamped | JointJog, duration: float, after: float = 0.5) -> int:
        """Command from the latest state for `duration` s of sim time, then stop; run `after` s more.
        Returns the first command's stamp."""
        self.command, start = command, self.latest_ns
        self.until_ns = start + round(duration * NS)
        self._publish(start)
        end = self.until_ns + round(after * NS)
        self.graph.spin_until(lambda: self.latest_ns >= end, WAIT, f"sim time {end / NS:.2f} s")
        self.command = None
        return start

    def tool(self, q: np.ndarray) -> pin.SE3:
        pin.framesForwardKinematics(self.model.model, self.data, q)
        return self.data.oMf[self.frame].copy()

    def between(self, start_ns: int, end_ns: int) -> tuple[np.ndarray, list[np.ndarray]]:
        stamps = sorted(s for s in self.states if start_ns <= s <= end_ns)
        return np.array([(s - start_ns) / NS for s in stamps]), [self.states[s] for s in stamps]


def twist(linear, angular=(0.0, 0.0, 0.0), frame: str = "base_link") -> TwistStamped:
    message = TwistStamped()
    message.header.frame_id = frame
    message.twist.linear.x, message.twist.linear.y, message.twist.linear.z = map(float, linear)
    message.twist.angular.x, message.twist.angular.y, message.twist.angular.z = map(float, angular)
    return message


def line_figures(teleop: Teleop, start_ns: int, velocity: np.ndarray) -> tuple[float, float, float, float]:
    """Speed error (over the run, and the worst step) [fraction], deviation from the line [m], rotation [rad]."""
    times, positions = teleop.between(start_ns, teleop.last_command_ns + round(DT * NS))
    poses = [teleop.tool(q) for q in positions]
    points = np.array([pose.translation for pose in poses])
    speed = np.linalg.norm(points[-1] - points[0]) / times[-1]
    steps = np.linalg.norm(np.diff(points, axis=0), axis=1) / np.diff(times)
    direction = velocity / np.linalg.norm(velocity)
    offsets = points - points[0]
    deviation = np.max(np.linalg.norm(offsets - np.outer(offsets @ direction, direction), axis=1))
    rotation = max(np.linalg.norm(pin.log3(pose.rotation @ poses[0].rotation.T)) for pose in poses)
    along = (points[-1] - points[0]) @ direction
    assert along > 0.0, "the tool moved the other way"
    target = np.linalg.norm(velocity)
    return abs(speed / target - 1.0), float(np.max(np.abs(steps / target - 1.0))), float(deviation), rotation


def time_to_stop(teleop: Teleop) -> float:
    """Sim seconds from the last command's stamp to the first state from which q no longer changes."""
    stamps = sorted(s for s in teleop.states if s >= teleop.last_command_ns)
    moving = [s for a, s in itertools.pairwise(stamps) if np.max(np.abs(teleop.states[s] - teleop.states[a])) > 1e-12]
    assert stamps[-1] - (moving[-1] if moving else stamps[0]) >= 0.3 * NS, "the robot did not stay stopped"
    return ((moving[-1] if moving else stamps[0]) - teleop.last_command_ns) / NS


@pytest.mark.parametrize(("frame", "linear"), [("base_link", (0.0, 0.1, 0.0)), ("tool0", (0.0, 0.0, 0.1))])
def test_a_twist_stream_moves_the_tool_along_a_line_at_the_commanded_speed_and_stops_on_timeout(graph, frame, linear):
    teleop = Teleop(graph, **EXACT)
    start_pose = teleop.tool(teleop.states[teleop.latest_ns])
    start = teleop.stream(twist(linear, frame=frame), duration=1.0)
    world = np.array(linear) if frame == "base_link" else start_pose.rotation @ np.array(linear)
    speed_error, step_error, deviation, rotation = line_figures(teleop, start, world)
    stop = time_to_stop(teleop)
    print(
        f"twist {linear} in {frame}: speed error {100 * speed_error:.3g} % (worst step {100 * step_error:.3g} %), "
        f"line deviation {deviation:.3g} m, rotation {rotation:.3g} rad, stopped {stop:.3f} s after the last command"
    )
    assert speed_error < 0.01 and step_error < 0.01
    assert deviation < 1e-4 and rotation < 1e-3
    assert stop == pytest.approx(TIMEOUT, abs=1e-9), "it stops once the command is older than the timeout"
    assert teleop.controller.servo_mode == "holding"
    assert set(teleop.statuses) == {0}, "NO_WARNING all along, far from singularities and bounds"


def test_a_joint_jog_moves_one_joint_at_the_commanded_velocity_and_holds_the_others(graph):
    teleop = Teleop(graph)
    jog = JointJog(joint_names=["joint_a3"], velocities=[0.2])
    start = teleop.stream(jog, duration=1.0)
    times, positions = teleop.between(start, teleop.last_command_ns + round(DT * NS))
    q = np.array(positions)
    rate = (q[-1, 2] - q[0, 2]) / times[-1]
    others = np.max(np.abs(np.delete(q - q[0], 2, axis=1)))
    stop = time_to_stop(teleop)
    print(f"jog joint_a3 at 0.2 rad/s: {rate:.6g} rad/s, others moved {others:.3g} rad, stopped after {stop:.3f} s")
    assert rate == pytest.approx(0.2, rel=0.01)
    assert others < 1e-9
    assert stop == pytest.approx(TIMEOUT, abs=1e-9)


def test_a_stale_stream_ends_in_a_hold_that_an_old_target_does_not_end_but_a_new_one_does(graph):
    from geometry_msgs.msg import PoseStamped

    teleop = Teleop(graph)
    node = graph.node("task_user")
    targets = node.create_publisher(PoseStamped, "target_pose", 10)
    teleop.stream(twist((0.05, 0.0, 0.0)), duration=0.3, after=0.3)
    held = teleop.states[teleop.latest_ns]
    teleop.graph.spin_for(0.2)
    np.testing.assert_array_equal(teleop.states[teleop.latest_ns], held)  # holds, does not jump back
    goal = teleop.tool(held)
    message = PoseStamped()
    message.header.frame_id = "base_link"
    message.pose.position.x, message.pose.position.y, message.pose.position.z = goal.translation - [0.05, 0.0, 0.0]
    quaternion = pin.Quaternion(goal.rotation)
    message.pose.orientation.x, message.pose.orientation.y = quaternion.x, quaternion.y
    message.pose.orientation.z, message.pose.orientation.w = quaternion.z, quaternion.w
    targets.publish(message)
    teleop.graph.spin_until(lambda: teleop.controller.servo_mode == "off", WAIT, "the task taking over")
    end = teleop.latest_ns + 3 * NS
    teleop.graph.spin_until(lambda: teleop.latest_ns >= end, WAIT, "3 s of the task")
    error = np.linalg.norm(teleop.tool(teleop.states[teleop.latest_ns]).translation - (goal.translation - [0.05, 0, 0]))
    assert error < 1e-3, f"the new target is reached: {error:.3g} m off"


def test_bad_servo_commands_are_refused_with_a_reason_and_counted_and_change_nothing(graph):
    teleop = Teleop(graph)
    controller = teleop.controller
    cases = [
        (twist((float("nan"), 0.0, 0.0)), "delta_twist_cmds", "not finite"),
        (twist((0.1, 0.0, 0.0), frame="no_such_frame"), "delta_twist_cmds", "no_such_frame"),
        (JointJog(joint_names=["joint_z"], velocities=[0.1]), "delta_joint_cmds", "unknown joint"),
        (JointJog(joint_names=["joint_a1"], velocities=[0.1]), "delta_joint_cmds", "ahead of this node's clock"),
        (JointJog(joint_names=["joint_a1", "joint_a2"], velocities=[0.1]), "delta_joint_cmds", "1 velocities"),
    ]
    before = teleop.states[teleop.latest_ns]

    def refused() -> int:
        return controller.rejected["delta_twist_cmds"] + controller.rejected["delta_joint_cmds"]

    for count, (message, topic, words) in enumerate(cases, start=1):
        future = "ahead" in words  # a wall-clock stamp, 1.8e9 s ahead of sim time
        message.header.stamp = time_msg(1_800_000_000 * NS if future else teleop.latest_ns)
        (teleop.twists if isinstance(message, TwistStamped) else teleop.jogs).publish(message)
        graph.spin_until(lambda count=count: refused() >= count, WAIT, f"the refusal of {words}")
        assert controller.last_rejection.startswith(topic) and words in controller.last_rejection
        print(controller.last_rejection)
    assert controller.servo_command is None and controller.servo_mode == "off"
    np.testing.assert_array_equal(teleop.states[teleop.latest_ns], before)
    graph.spin_until(lambda: teleop.statuses.count(-1) >= len(cases), WAIT, "INVALID on ~/status")
    teleop.stream(twist((0.0, 0.05, 0.0)), duration=0.2)  # alive: the next good command moves it
    moved = teleop.tool(teleop.states[teleop.latest_ns]).translation - teleop.tool(before).translation
    assert np.linalg.norm(moved) > 5e-3


def test_near_the_wrist_singularity_the_status_reports_it_on_the_topic_and_in_words(graph):
    """Joint a5 at 0.1 rad: sigma_min of the tool's J is 0.0296, under damping_threshold 0.05."""
    teleop = Teleop(graph, start=[1.57, -1.2, 0.3, 0.0, 0.1, 0.0], singularity_robust=True)
    teleop.stream(twist((0.0, 0.05, 0.0)), duration=0.3, after=0.0)
    codes = sorted(set(teleop.statuses))
    values: dict = {}
    warnings = teleop.controller.servo_diagnostics(values)
    print(f"statuses {codes}; /diagnostics servo_status: {values['servo_status']}")
    assert set(codes) & {1, 2, 3}, f"a singularity code among {codes}"
    assert values["servo_input"] == "twist"
    assert teleop.statuses[-1] in (1, 2, 3) and warnings and "singularity" in warnings[0]


def test_a_twist_on_the_position_interface_keeps_its_speed_and_line(graph):
    """output_interface position: q_d = q_0 + integral of u, which the sim's setpoint follows one step late."""
    teleop = Teleop(graph, output_interface="position", **EXACT)
    start = teleop.stream(twist((0.0, 0.1, 0.0)), duration=1.0)
    # a position command sampled at t is where the sim is at t + dt: the motion starts one step later
    speed_error, step_error, deviation, rotation = line_figures(teleop, start + round(DT * NS), np.array([0, 0.1, 0]))
    assert rotation < 1e-3
    stop = time_to_stop(teleop)
    print(
        f"position interface: speed error {100 * speed_error:.3g} % (worst step {100 * step_error:.3g} %), "
        f"line deviation {deviation:.3g} m, stopped {stop:.3f} s after the last command"
    )
    assert speed_error < 0.01 and step_error < 0.01 and deviation < 1e-4
    assert stop == pytest.approx(TIMEOUT, abs=1e-9)


def test_a_jog_into_a_joint_limit_stops_at_the_supervisors_margin_with_joint_bound(graph):
    """joint_a5 from 0.8 rad at 1 rad/s toward its upper limit 2.094 rad, supervised with the 0.05 rad margin."""
    teleop = Teleop(graph, supervise=True)
    upper = teleop.model.upper[4]
    teleop.stream(JointJog(joint_names=["joint_a5"], velocities=[1.0]), duration=2.0, after=0.0)
    final = teleop.states[teleop.latest_ns][4]
    print(f"jog into the limit: joint_a5 stopped at {final:.6g} rad, {upper - final:.4g} rad from its limit")
    assert upper - 0.05 - 1.0 * DT <= final <= upper - 0.05
    assert teleop.statuses[-1] == 6 and teleop.controller.servo_status.name == "JOINT_BOUND"


def test_unitless_commands_are_scaled_as_servo_scales_them_and_beyond_one_refused(graph):
    """command_in_type unitless: 0.5 of scale.linear 0.4 m/s is 0.2 m/s; a component of 1.5 is refused."""
    teleop = Teleop(graph, command_in_type="unitless", **EXACT)
    refused = twist((1.5, 0.0, 0.0))
    refused.header.stamp = time_msg(teleop.latest_ns)
    teleop.twists.publish(refused)
    graph.spin_until(lambda: teleop.controller.rejected["delta_twist_cmds"] == 1, WAIT, "the refusal")
    assert "outside [-1, 1]" in teleop.controller.last_rejection
    start = teleop.stream(twist((0.0, 0.5, 0.0)), duration=0.5)
    speed_error, _, deviation, _ = line_figures(teleop, start, np.array([0.0, 0.2, 0.0]))
    print(f"unitless 0.5 x 0.4 m/s: speed error {100 * speed_error:.3g} %, line deviation {deviation:.3g} m")
    # the Euler step's second-order drift, held by the feedback at a lag that grows with the speed
    assert speed_error < 0.01 and deviation < 2e-4


def test_with_a_stop_duration_the_tool_decelerates_evenly_along_the_line_then_holds(graph):
    """servo_stop_duration T = 0.1 s: from the stale state t_s the velocity is v (1 - k dt / T), k = 0..9;
    the tool runs on sum = v dt (N + 1) / 2 = v (T + dt) / 2 = 5.5 mm and is still at t_s + T."""
    stop_duration, velocity = 0.1, np.array([0.0, 0.1, 0.0])
    teleop = Teleop(graph, servo_stop_duration=stop_duration, **EXACT)
    teleop.stream(twist(velocity), duration=1.0, after=0.7)
    stale_ns = teleop.last_command_ns + round(TIMEOUT * NS)
    times, positions = teleop.between(stale_ns, stale_ns + round(stop_duration * NS))
    points = np.array([teleop.tool(q).translation for q in positions])
    run_on = (points[-1] - points[0]) @ (velocity / np.linalg.norm(velocity))
    speeds = np.linalg.norm(np.diff(points, axis=0), axis=1) / np.diff(times)
    expected = np.linalg.norm(velocity) * (stop_duration + DT) / 2.0
    stop = time_to_stop(teleop)
    print(
        f"stop over {stop_duration} s: ran on {1e3 * run_on:.4g} mm (closed form {1e3 * expected:.4g} mm), "
        f"step speeds {np.array2string(speeds, precision=4)} m/s, still {stop:.3f} s after the last command"
    )
    assert run_on == pytest.approx(expected, rel=0.01)
    np.testing.assert_allclose(speeds, np.linalg.norm(velocity) * (1.0 - np.arange(10) * DT / stop_duration), rtol=0.01)
    assert stop == pytest.approx(TIMEOUT + stop_duration, abs=1e-9)


#: The effort output's computed torque gain Kp [1/s^2] (effort_kp's default).
EFFORT_KP = 400.0


def loss_lag(teleop: Teleop, q: np.ndarray, rate: np.ndarray) -> np.ndarray:
    """e = H(q)^-1 tau_l(qd) / Kp [rad]: how far the computed torque's PD lets q lag q_ref at the rate qd, the
    joint losses tau_l = D qd + F_c tanh(qd / v_eps) (the URDF's <dynamics>) being left to it."""
    dynamics = RigidBodyDynamics(teleop.model)
    return np.linalg.solve(dynamics.mass_matrix(q), dynamics.losses(rate)) / EFFORT_KP


def stop_on_effort(teleop: Teleop, coordinates) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """From the last command on: sim time [s], the distance of coordinates(q) from its value at the stale
    state (the hold, TIMEOUT after the last command) and its speed per step."""
    stamps = np.array(sorted(s for s in teleop.states if s >= teleop.last_command_ns))
    values = np.array([coordinates(teleop.states[s]) for s in stamps])
    times = (stamps - teleop.last_command_ns) / NS
    hold = values[np.searchsorted(times, TIMEOUT - 1e-9)]
    speeds = np.r_[np.linalg.norm(np.diff(values, axis=0), axis=1) / np.diff(times), 0.0]
    return times, np.linalg.norm(values - hold, axis=1), speeds


def test_a_twist_on_the_effort_interface_tracks_with_the_computed_torque_lag_and_brakes_on_timeout(graph):
    """output_interface effort (the KR5's dynamics): computed torque along q_ref = integral of u, the notes'
    law, which leaves the joint losses to its PD (Kp 400, Kd 40), so the tool lags where velocity and position
    have none: at START's joint rates for 0.1 m/s along y, J e (e = H^-1 tau_l / Kp) is 1.07 mm and 19.0 mrad.
    Measured, 0.1 m/s along base y for 1 s: speed over the run 0.22 % off (the start's lag caught up by an
    overshoot to 109.6 mm/s at 0.11 s), 0.28 % off at worst from 0.5 s, 0.52 mm from the line and 16.4 mrad of
    rotation, both within that lag (velocity interface: < 1e-4 m, < 1e-3 rad). The stale state (TIMEOUT after
    the last command) brakes in one step (qdd_ref = -u / dt), rebounds at 26 mm/s the next, under 10 mm/s from
    the one after; the PD then pulls q onto q_ref, which leads it by the lag, while the pose task pulls q_ref
    back to the hold: 0.68 mm past the hold at most, under 1 mm/s from 1.04 s, within 0.1 mm of it from 2.1 s."""
    teleop = Teleop(graph, output_interface="effort", **EXACT)
    velocity = np.array([0.0, 0.1, 0.0])
    jacobian = pin.computeFrameJacobian(
        teleop.model.model, teleop.data, np.array(START), teleop.frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    )
    lag = jacobian @ loss_lag(teleop, np.array(START), np.linalg.solve(jacobian, np.r_[velocity, 0.0, 0.0, 0.0]))
    start = teleop.stream(twist(velocity), duration=1.0, after=3.0)
    speed_error, _, deviation, rotation = line_figures(teleop, start, velocity)
    times, positions = teleop.between(start, teleop.last_command_ns)
    points = np.array([teleop.tool(q).translation for q in positions])
    speeds = np.linalg.norm(np.diff(points, axis=0), axis=1) / np.diff(times)
    steady_error = np.max(np.abs(speeds[times[1:] >= 0.5] / 0.1 - 1.0))
    after, distance, stopping = stop_on_effort(teleop, lambda q: teleop.tool(q).translation)
    held = after >= TIMEOUT
    print(
        f"effort twist: speed error {100 * speed_error:.3g} % (from 0.5 s, worst step {100 * steady_error:.3g} %), "
        f"peak {speeds.max():.4g} m/s, line deviation {deviation:.3g} m, rotation {rotation:.3g} rad (lag J e: "
        f"{np.linalg.norm(lag[:3]):.3g} m, {np.linalg.norm(lag[3:]):.3g} rad); after the stale state: "
        f"{1e3 * distance[held].max():.3g} mm past the hold at most, {1e3 * distance[-1]:.3g} mm at {after[-1]:.2f} s"
    )
    assert speed_error < 0.01 and steady_error < 0.01 and speeds.max() < 1.15 * 0.1
    assert deviation < np.linalg.norm(lag[:3]) and rotation < np.linalg.norm(lag[3:])
    assert teleop.controller.servo_mode == "holding"
    assert np.all(stopping[after >= TIMEOUT + 2 * DT] < 0.01), "under a tenth of the speed two steps after"
    assert distance[held].max() < 1e-3 and distance[-1] < 2e-4


def test_a_joint_jog_on_the_effort_interface_lags_by_its_losses_over_kp_and_returns_to_the_hold(graph):
    """joint_a3 at 0.2 rad/s for 1 s on the effort interface. Moving, joint_a3 loses tau_l = D qd + F_c =
    0.5 * 0.2 + 1.0 = 1.1 N m, which the notes' computed torque leaves to its PD: q lags q_ref by
    e = H^-1 tau_l / Kp, 4.7 mrad on joint_a3 and 1.1 mrad on joint_a2 by the coupling. Measured: 0.32 % off
    0.2 rad/s over the run, 1.8 % at worst from 0.5 s (the lag being caught up), the other joints within
    0.64 mrad of where they were (velocity interface: 1e-9), under their coupled lag; after the stale state it
    goes 2.5 mrad past the hold, under the lag e_3 that the PD closes while the joint task pulls q_ref back,
    under a tenth of the rate from two steps after, and within 0.1 mrad of the hold from 1.84 s."""
    teleop = Teleop(graph, output_interface="effort")
    lag = loss_lag(teleop, np.array(START), np.array([0.0, 0.0, 0.2, 0.0, 0.0, 0.0]))
    start = teleop.stream(JointJog(joint_names=["joint_a3"], velocities=[0.2]), duration=1.0, after=3.0)
    times, positions = teleop.between(start, teleop.last_command_ns + round(DT * NS))
    q = np.array(positions)
    mean_rate = (q[-1, 2] - q[0, 2]) / times[-1]
    rates = np.diff(q[:, 2]) / np.diff(times)
    steady_error = np.max(np.abs(rates[times[1:] >= 0.5] / 0.2 - 1.0))
    others = np.max(np.abs(np.delete(q - q[0], 2, axis=1)))
    after, distance, stopping = stop_on_effort(teleop, lambda q: q[2:3])
    held = after >= TIMEOUT
    print(
        f"effort jog joint_a3: {mean_rate:.6g} rad/s (from 0.5 s, worst step {100 * steady_error:.3g} % off), "
        f"others moved {others:.3g} rad; lag H^-1 tau_l / Kp = {np.array2string(lag, precision=4)} rad; "
        f"{distance[held].max():.3g} rad past the hold at most, {distance[-1]:.3g} rad at {after[-1]:.2f} s"
    )
    assert mean_rate == pytest.approx(0.2, rel=0.01) and steady_error < 0.03
    assert others < np.max(np.abs(np.delete(lag, 2)))
    assert np.all(stopping[after >= TIMEOUT + 2 * DT] < 0.1 * 0.2), "under a tenth of the rate two steps after"
    assert distance[held].max() < lag[2] and distance[-1] < 2e-4
