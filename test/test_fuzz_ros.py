"""Fuzz through ROS: thousands of malformed or hostile messages (10,000 per topic in the
benchmark `fuzz_ros`) on every input topic of robot_sim and kinematic_controller, published
from a test node, several topics at once.

Every message is generated from a seeded random generator together with its verdict, which
comes from the topic contract (DESIGN.md, "Bad input"), not from the node's code: a command
is valid when it has one finite number per joint (out-of-limit values are clamped, not
refused); a pose when its frame is the base frame (or empty), its numbers are finite and
its quaternion's norm is within 1e-3 of 1; a joint state when it names every model joint
(others are ignored) with as many positions as names and finite model-joint positions; a
reference when it names the controller's frame (or none), is in the base frame and has
points with finite numbers and unit quaternions. Stamps far in the past or future do not
make a message invalid (no node checks them: a constant target or a setpoint has no time).

The test paces itself so that DDS drops nothing: one message per topic per round, and the
next round only when the node has taken the last one (receipts counted by a thin subclass
that wraps the node's callbacks). So received == sent, and the node's own rejection
counters must equal the number of invalid messages exactly. Asserted: 0 exceptions out of
any callback, 0 NaN in any published state or command, every refusal counted, and the node
answers a valid message afterwards.
"""

from __future__ import annotations

import math
import os
import time
from collections import Counter
from collections.abc import Callable, Iterator

import numpy as np
import pinocchio as pin
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, Transform, Twist
from graph import parameters
from processes import logs, ros_args, running
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension
from trajectory_msgs.msg import (
    JointTrajectory,
    JointTrajectoryPoint,
    MultiDOFJointTrajectory,
    MultiDOFJointTrajectoryPoint,
)

from control_core.model.robot_model import Kinematics, RobotModel
from control_core.simulation.simulator import Interface
from kinematic_controller.node import KinematicControllerNode
from robot_sim.node import RobotSimNode
from ros_adapters.messages import time_msg

KR5 = RobotModel.shipped("kuka_kr5")
N = KR5.nq
FRAME = KR5.default_end_effector
BASE = KR5.base_frame
#: Messages per topic. Paced so that nothing is dropped, a round of four takes ~12 ms on this
#: loaded 2-core machine (170-300 messages/s): 500 keep the test at ~10 s a node; the benchmark
#: `fuzz_ros` runs 10,000 (FUZZ_ROUNDS=10000).
ROUNDS = int(os.environ.get("FUZZ_ROUNDS", "500"))
HUGE = 1_000_000  # values in a huge array
HUGE_EVERY = max(ROUNDS // 3, 1)  # a huge message every this many rounds: 3 per topic
SPECIALS = (math.nan, math.inf, -math.inf)
FAR_FUTURE = (2**31 - 1) * 1_000_000_000
FUZZ = "fuzz"  # header.frame_id of the fuzzer's joint states
FUZZ_OFFSET = 424_242  # layout.data_offset of the fuzzer's commands (the controller's: 0)
BAD_FRAMES = ("map", "world", "tool0 ", "ünïcode_frame", "x" * 10_000, "/base_link")

Verdict = bool  # True: a valid message, the node must take it


def _start_q() -> np.ndarray:
    return np.array(KR5.initial_positions, dtype=float)


def _reachable_poses(count: int, rng: np.random.Generator) -> list[tuple[np.ndarray, np.ndarray]]:
    """(position, quaternion xyzw) of the end effector at configurations near the start: poses
    the IK reaches (from the forward kinematics, an independent source)."""
    kinematics = Kinematics(KR5)
    poses = []
    for _ in range(count):
        q = np.clip(_start_q() + rng.uniform(-0.2, 0.2, N), KR5.lower, KR5.upper)
        kinematics.update(q)
        pose = kinematics.pose(KR5.frame_id(FRAME))
        poses.append((pose.position.copy(), pin.Quaternion(pose.rotation).coeffs().copy()))
    return poses


def _stamp(rng: np.random.Generator) -> int:
    """Now, the epoch, or the far future [ns]."""
    choice = rng.integers(3)
    return [time.time_ns(), 0, FAR_FUTURE][choice]


def _huge(index: int) -> bool:
    return index % HUGE_EVERY == HUGE_EVERY - 1


# Messages -------------------------------------------------------------------------------------
def commands(rng: np.random.Generator, topic: str, rounds: int = ROUNDS) -> Iterator[tuple[Float64MultiArray, Verdict]]:
    """Float64MultiArray commands for robot_sim: about 1 in 5 valid (some beyond the limits, some
    with a hostile layout), the rest of a wrong length, with NaN or inf, or huge."""
    scale = {"velocity_commands": KR5.velocity_limit, "position_commands": KR5.upper, "effort_commands": 50.0}[topic]
    for index in range(rounds):
        message = Float64MultiArray()
        message.layout.data_offset = FUZZ_OFFSET  # robot_sim ignores the layout; a monitor does not
        kind = rng.integers(5)
        if _huge(index):
            message.data = np.full(HUGE, 0.1).tolist()
            yield message, False
            continue
        if kind == 0:  # valid: within or beyond the limits (clamped), maybe a nonsense layout
            values = rng.uniform(-1.5, 1.5, N) * scale
            if rng.integers(2):
                message.layout.dim = [MultiArrayDimension(label="\x00garbage", size=2**31, stride=7)]
            message.data = values.tolist()
            yield message, True
        elif kind == 1:  # wrong length
            message.data = rng.normal(size=int(rng.choice([0, 1, N - 1, N + 1, 3 * N, 100]))).tolist()
            yield message, False
        else:  # a NaN or an infinity somewhere (also with 1e308 beside it)
            values = rng.normal(size=N)
            special, large = rng.choice(N, size=2, replace=False)
            values[special] = SPECIALS[kind - 2]
            if rng.integers(2):
                values[large] = 1e308
            message.data = values.tolist()
            yield message, False


def _pose_fields(rng: np.random.Generator, reachable: list) -> tuple[list[float], Verdict, str]:
    """Seven numbers (position, quaternion xyzw), whether they are valid, and what they are."""
    position, quaternion = reachable[rng.integers(len(reachable))]
    values = np.concatenate((position, quaternion))
    kind = rng.integers(6)
    if kind == 0:
        return values.tolist(), True, "reachable"
    if kind == 1:  # a NaN or inf anywhere
        values[rng.integers(7)] = SPECIALS[rng.integers(3)]
        return values.tolist(), False, "non-finite"
    if kind == 2:  # a quaternion scaled off unit, or zero
        values[3:] *= rng.choice([0.0, 0.5, 1.01, 3.0, 1e300])
        return values.tolist(), False, "non-unit quaternion"
    if kind == 3:  # nearly unit (within the 1e-3 the contract allows): normalized, valid
        values[3:] *= 1.0 + rng.uniform(-5e-4, 5e-4)
        return values.tolist(), True, "nearly unit quaternion"
    if kind == 4:  # an unknown frame: the numbers may be fine
        return values.tolist(), False, "unknown frame"
    values[:3] = rng.choice([1e300, -1e300, 1e10]) * rng.normal(size=3)  # finite, absurdly far
    return values.tolist(), None, "far"  # None: the verdict depends on the receiver


def pose_stamped_messages(
    rng: np.random.Generator, reachable: list, far_is_valid: bool, rounds: int = ROUNDS
) -> Iterator[tuple[PoseStamped, Verdict]]:
    """PoseStamped for pose_command (the sim: a far pose is unreachable, refused) and target_pose
    (the controller: a far target is a valid, constant target; it must not make NaN)."""
    for _ in range(rounds):
        values, verdict, kind = _pose_fields(rng, reachable)
        if verdict is None:
            verdict = far_is_valid
        message = PoseStamped()
        message.header.stamp = time_msg(_stamp(rng))
        frames = BAD_FRAMES if kind == "unknown frame" else ("", BASE)
        message.header.frame_id = frames[rng.integers(len(frames))]
        p, o = message.pose.position, message.pose.orientation
        p.x, p.y, p.z, o.x, o.y, o.z, o.w = values
        yield message, verdict


def joint_states(rng: np.random.Generator, rounds: int = ROUNDS) -> Iterator[tuple[JointState, Verdict]]:
    """JointState for the controller: valid ones name the model's joints in any order, maybe with
    others (a gripper), at any stamp and even beyond the limits; invalid ones lack a joint, have
    more or fewer positions than names, a non-finite model-joint position, or are huge."""
    names = list(KR5.joint_names)
    for index in range(rounds):
        message = JointState()
        message.header.stamp = time_msg(_stamp(rng))
        message.header.frame_id = FUZZ  # the controller ignores it; a monitor tells them from the sim's
        if _huge(index):
            message.name = names
            message.position = np.zeros(HUGE).tolist()
            yield message, False
            continue
        order = rng.permutation(N)
        q = np.clip(_start_q() + rng.uniform(-0.3, 0.3, N), KR5.lower, KR5.upper)
        kind = rng.integers(6)
        message.name = [names[i] for i in order]
        positions = q[order]
        valid = True
        if kind == 0:  # extra joints, ignored
            message.name += ["gripper_left", "gripper_right"]
            positions = np.concatenate((positions, [0.01, 0.02]))
        elif kind == 1:  # beyond the limits: the state is what it is
            positions = positions + rng.choice([-1, 1]) * 4.0
        elif kind == 2:  # a model joint missing, or unknown names only
            if rng.integers(2):
                drop = rng.integers(N)
                message.name.pop(drop)
                positions = np.delete(positions, drop)
            else:
                message.name = [f"joint_{i}_unknown" for i in range(N)]
            valid = False
        elif kind == 3:  # more or fewer positions than names
            positions = positions[: rng.integers(N)] if rng.integers(2) else np.concatenate((positions, [0.0]))
            valid = False
        elif kind == 4:  # a non-finite model-joint position
            positions = positions.copy()
            positions[rng.integers(N)] = SPECIALS[rng.integers(3)]
            valid = False
        message.position = positions.tolist()
        yield message, valid


def references(
    rng: np.random.Generator, reachable: list, rounds: int = ROUNDS
) -> Iterator[tuple[MultiDOFJointTrajectory, Verdict]]:
    """MultiDOFJointTrajectory for the pose controller: valid ones for its frame (or unnamed) in
    the base frame, with finite numbers (some absurdly large) and unit quaternions; invalid ones
    for another frame, in another frame, with no points, a point with no transform, a NaN, a
    non-unit quaternion, or 2,000 points the last of which is broken."""
    for index in range(rounds):
        message = MultiDOFJointTrajectory()
        message.header.stamp = time_msg(_stamp(rng))
        message.joint_names = [[], [FRAME]][rng.integers(2)]
        message.header.frame_id = ["", BASE][rng.integers(2)]
        position, quaternion = reachable[rng.integers(len(reachable))]
        count = 2_000 if _huge(index) else int(rng.integers(1, 4))
        numbers = np.tile(np.concatenate((position, quaternion, np.zeros(12))), (count, 1))
        numbers[:, 7:19] = rng.normal(scale=0.05, size=(count, 12))
        kind = rng.integers(9)
        valid = not _huge(index)
        if _huge(index):
            numbers[-1, 0] = math.nan
        elif kind == 0:
            message.joint_names = [FRAME, "link_3"] if rng.integers(2) else ["unknown_frame"]
            valid = False
        elif kind == 1:
            message.header.frame_id = BAD_FRAMES[rng.integers(len(BAD_FRAMES))]
            valid = False
        elif kind == 2:
            count = 0
            valid = False
        elif kind == 3:
            numbers[rng.integers(count), rng.integers(19)] = SPECIALS[rng.integers(3)]
            valid = False
        elif kind == 4:
            numbers[rng.integers(count), 3:7] *= rng.choice([0.0, 0.9, 2.0])
            valid = False
        elif kind == 5:  # absurdly large but finite feedforward and position: valid, must not make NaN
            numbers[rng.integers(count), [0, 7, 10, 13]] = rng.choice([1e300, -1e300, 1e150])
        points = []
        for k in range(count):
            row = numbers[k].tolist()
            point = MultiDOFJointTrajectoryPoint(time_from_start=time_msg(k * 10_000_000))
            transform = Transform()
            transform.translation.x, transform.translation.y, transform.translation.z = row[0:3]
            r = transform.rotation
            r.x, r.y, r.z, r.w = row[3:7]
            point.transforms = [transform]
            if kind != 7:  # kind 7: no twists, valid (zero feedforward)
                velocity, acceleration = Twist(), Twist()
                velocity.linear.x, velocity.linear.y, velocity.linear.z = row[7:10]
                velocity.angular.x, velocity.angular.y, velocity.angular.z = row[10:13]
                acceleration.linear.x, acceleration.linear.y, acceleration.linear.z = row[13:16]
                acceleration.angular.x, acceleration.angular.y, acceleration.angular.z = row[16:19]
                point.velocities, point.accelerations = [velocity], [acceleration]
            points.append(point)
        if kind == 6 and count:  # a point with no transform
            points[rng.integers(count)].transforms = []
            valid = False
        message.points = points
        yield message, valid


def joint_references(rng: np.random.Generator, rounds: int = ROUNDS) -> Iterator[tuple[JointTrajectory, Verdict]]:
    """JointTrajectory for the joint controller: valid ones name every model joint in any order
    (maybe with others) with matching, finite positions and optional derivatives; invalid ones
    lack a joint, have no points, mismatched lengths, a NaN, or 1e6 positions."""
    names = list(KR5.joint_names)
    for index in range(rounds):
        message = JointTrajectory()
        message.header.stamp = time_msg(_stamp(rng))
        order = list(rng.permutation(N))
        message.joint_names = [names[i] for i in order]
        if _huge(index):
            message.points = [JointTrajectoryPoint(positions=np.zeros(HUGE).tolist())]
            yield message, False
            continue
        kind = rng.integers(7)
        count = int(rng.integers(1, 4))
        width = N
        if kind == 0:  # extra joints
            message.joint_names += ["gripper"]
            width = N + 1
        rows = [
            (np.clip(_start_q() + rng.uniform(-0.3, 0.3, N), KR5.lower, KR5.upper), rng.normal(size=N) * 0.1)
            for _ in range(count)
        ]
        points = []
        for k, (q, qd) in enumerate(rows):
            positions = np.append(q[order], 0.0) if width > N else q[order]
            velocities = np.append(qd[order], 0.0) if width > N else qd[order]
            point = JointTrajectoryPoint(positions=positions.tolist(), time_from_start=time_msg(k * 10_000_000))
            if rng.integers(2):
                point.velocities = velocities.tolist()
            points.append(point)
        valid = True
        if kind == 1:
            message.joint_names = message.joint_names[1:]
            valid = False
        elif kind == 2:
            points = []
            valid = False
        elif kind == 3:
            points[rng.integers(count)].positions = points[0].positions[:-1]
            valid = False
        elif kind == 4:
            points[rng.integers(count)].velocities = [0.0] * (width + 2)
            valid = False
        elif kind == 5:
            values = list(points[0].positions)
            values[rng.integers(N)] = SPECIALS[rng.integers(3)]
            points[0].positions = values
            valid = False
        message.points = points
        yield message, valid


# The nodes, with their receipts counted --------------------------------------------------------
def _counting(node_class: type, callbacks: tuple[str, ...]) -> type:
    """A subclass of node_class whose callbacks count what they receive, per callback, and
    record any exception that escapes one (a node must never die of its input)."""

    def wrapped(name: str) -> Callable:
        original = getattr(node_class, name)

        def callback(self, *args):
            # on_command(interface, setter, data) serves three topics: counted per interface.
            self.received[f"{name}:{args[0].value}" if name == "on_command" else name] += 1
            try:
                return original(self, *args)
            except Exception as error:  # a node dies of what escapes a callback: record it
                self.escaped.append(f"{name}: {type(error).__name__}: {error}")

        return callback

    def __init__(self, **kwargs):
        self.received, self.escaped = Counter(), []
        node_class.__init__(self, **kwargs)

    namespace = {"__init__": __init__, **{name: wrapped(name) for name in callbacks}}
    return type(f"Counting{node_class.__name__}", (node_class,), namespace)


CountingSim = _counting(RobotSimNode, ("on_command", "on_pose_command"))
CountingController = _counting(
    KinematicControllerNode, ("on_joint_states", "on_reference", "on_target_pose", "on_joint_reference")
)


def _fuzz(
    graph, publishers: dict, streams: dict, received: Callable[[str], int], detail: Callable[[], str] = str
) -> dict[str, tuple[int, int]]:
    """One message per topic per round, the next round once every topic's message has been
    received (a round with huge messages: one topic at a time); (sent, invalid) per topic.
    Fails if a node stops taking messages."""
    sent, invalid = Counter(), Counter()
    iterators = {topic: iter(stream) for topic, stream in streams.items()}

    def wait() -> None:
        deadline = time.monotonic() + 20.0  # a round takes ~12 ms; a huge message ~0.5 s
        while not all(received(topic) == sent[topic] for topic in sent):
            if time.monotonic() > deadline:
                taken = {topic: received(topic) for topic in sent}
                raise AssertionError(f"the nodes stopped taking messages: {dict(sent)} sent, {taken} taken{detail()}")
            graph.executor.spin_once(timeout_sec=0.05)

    rounds = 0
    while iterators:
        for topic in list(iterators):
            try:
                message, valid = next(iterators[topic])
            except StopIteration:
                del iterators[topic]
                continue
            publishers[topic].publish(message)
            sent[topic] += 1
            invalid[topic] += not valid
            if _huge(rounds):
                wait()
        wait()
        rounds += 1
    return {topic: (sent[topic], invalid[topic]) for topic in sent}


def _assert_finite(messages: list, what: str) -> None:
    bad = [m for m in messages if not np.all(np.isfinite(m))]
    assert not bad, f"{len(bad)} of {len(messages)} {what} have NaN or inf, e.g. {bad[0]}"


# The tests ----------------------------------------------------------------------------------
SIM_TOPICS = {
    "velocity_commands": ("velocity", Float64MultiArray),
    "position_commands": ("position", Float64MultiArray),
    "effort_commands": ("effort", Float64MultiArray),
    "pose_command": ("pose", PoseStamped),
}


def test_robot_sim_takes_thousands_of_hostile_messages_per_topic_and_counts_every_refusal(graph):
    sim = graph.add(CountingSim, mode="realtime", dt=0.01, command_timeout=0.1)
    probe = graph.node("fuzzer")
    states: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
    probe.create_subscription(
        JointState,
        "joint_states",
        lambda m: states.append((np.array(m.position), np.array(m.velocity), np.array(m.effort))),
        1000,
    )
    publishers = {topic: probe.create_publisher(kind, topic, 10) for topic, (_, kind) in SIM_TOPICS.items()}
    for topic, publisher in publishers.items():
        graph.spin_until(lambda p=publisher: p.get_subscription_count() > 0, 10, f"robot_sim subscribed to {topic}")
    graph.spin_until(lambda: states, 10, "joint_states")
    rng = np.random.default_rng(11)
    reachable = _reachable_poses(8, rng)
    streams = {topic: commands(rng, topic) for topic in SIM_TOPICS if topic != "pose_command"}
    streams["pose_command"] = pose_stamped_messages(rng, reachable, far_is_valid=False)

    def counters(topic: str):
        return sim.sim.counters[Interface(SIM_TOPICS[topic][0])]

    def received(topic: str) -> int:
        return sim.received["on_pose_command" if topic == "pose_command" else f"on_command:{SIM_TOPICS[topic][0]}"]

    started = time.monotonic()
    counts = _fuzz(graph, publishers, streams, received)
    elapsed = time.monotonic() - started
    assert not sim.escaped, f"exceptions escaped robot_sim's callbacks: {sim.escaped[:3]}"
    for topic, (sent, invalid) in counts.items():
        interface = counters(topic)
        assert sent >= ROUNDS
        assert interface.rejected == invalid, f"{topic}: {invalid} invalid sent, {interface.rejected} refused"
        assert interface.accepted == sent - invalid, f"{topic}: {sent - invalid} valid sent, {interface.accepted} taken"
    _assert_finite([q for q, _, _ in states] + [v for _, v, _ in states] + [e for *_, e in states], "joint states")
    positions = np.array([q for q, _, _ in states])
    assert np.all(positions >= KR5.lower) and np.all(positions <= KR5.upper), "a published state beyond the limits"
    values = {kv.key: kv.value for kv in sim.diagnostics.status().values}
    assert int(values["rejected_commands"]) == sum(invalid for _, invalid in counts.values())

    # Still answers: a valid velocity command moves the robot.
    before = len(states)
    publishers["velocity_commands"].publish(Float64MultiArray(data=[0.2] * N))
    graph.spin_until(
        lambda: any(np.allclose(v, 0.2) for _, v, _ in states[before:]), 5, "a state moving at the commanded 0.2 rad/s"
    )
    print(
        f"robot_sim fuzz: {sum(s for s, _ in counts.values())} messages in {elapsed:.1f} s "
        f"({sum(s for s, _ in counts.values()) / elapsed:.0f} /s); "
        + ", ".join(f"{t}: {s} sent, {i} refused" for t, (s, i) in counts.items())
        + f"; {len(states)} states, none NaN"
    )


CONTROLLER_TOPICS = {
    "joint_states": JointState,
    "reference": MultiDOFJointTrajectory,
    "target_pose": PoseStamped,
    "joint_reference": JointTrajectory,
}
CALLBACKS = {
    "joint_states": "on_joint_states",
    "reference": "on_reference",
    "target_pose": "on_target_pose",
    "joint_reference": "on_joint_reference",
}


def test_kinematic_controller_takes_thousands_of_hostile_messages_per_topic_and_counts_every_refusal(graph):
    """Two controllers on the same topics: a pose task (reference, target_pose) and the joint
    task (joint_reference); each refuses the other's target topics, all counted."""
    pose = graph.add(CountingController, robot="kuka_kr5", task="pose")
    joint = CountingController(context=graph.context, parameter_overrides=parameters(robot="kuka_kr5", task="joint"))
    # The node's name is kinematic_controller; a second one beside it shares the topics.
    graph.nodes.append(joint)
    graph.executor.add_node(joint)
    probe = graph.node("fuzzer")
    outputs: list[np.ndarray] = []
    probe.create_subscription(Float64MultiArray, "velocity_commands", lambda m: outputs.append(np.array(m.data)), 1000)
    publishers = {topic: probe.create_publisher(kind, topic, 10) for topic, kind in CONTROLLER_TOPICS.items()}
    for topic, publisher in publishers.items():
        graph.spin_until(lambda p=publisher: p.get_subscription_count() == 2, 10, f"both controllers on {topic}")
    graph.spin_until(lambda: probe.count_publishers("velocity_commands") == 2, 10, "both controllers' outputs")
    rng = np.random.default_rng(12)
    reachable = _reachable_poses(8, rng)
    streams = {
        "joint_states": joint_states(rng),
        "reference": references(rng, reachable),
        "target_pose": pose_stamped_messages(rng, reachable, far_is_valid=True),
        "joint_reference": joint_references(rng),
    }

    def received(topic: str) -> int:
        return min(node.received[CALLBACKS[topic]] for node in (pose, joint))

    started = time.monotonic()
    counts = _fuzz(graph, publishers, streams, received, lambda: f"; pose {pose.received}, joint {joint.received}")
    elapsed = time.monotonic() - started
    for node in (pose, joint):
        assert not node.escaped, f"exceptions escaped the controller's callbacks: {node.escaped[:3]}"
        for topic in CONTROLLER_TOPICS:
            assert node.received[CALLBACKS[topic]] == counts[topic][0]
    _assert_finite(outputs, "velocity commands")
    # What each refused: the invalid messages of its own topics, every message of the other's.
    expected = {
        pose: {
            "joint_states": counts["joint_states"][1],
            "references": counts["reference"][1],
            "target_poses": counts["target_pose"][1],
            "joint_references": counts["joint_reference"][0],
        },
        joint: {
            "joint_states": counts["joint_states"][1],
            "references": counts["reference"][0],
            "target_poses": counts["target_pose"][0],
            "joint_references": counts["joint_reference"][1],
        },
    }
    for node, refusals in expected.items():
        values = {kv.key: kv.value for kv in node.diagnostics.status().values}
        seen = {key: int(values[f"rejected_{key}"]) for key in refusals}
        assert seen == refusals, f"{node.parameter_values['task']} controller refused {seen}, expected {refusals}"
        assert node.cycles > 0, "no valid state got a command during the fuzz"

    # Still answers: a valid target and a valid state get a finite command from the pose controller.
    position, quaternion = reachable[0]
    target = PoseStamped()
    target.header.frame_id = BASE
    p, o = target.pose.position, target.pose.orientation
    p.x, p.y, p.z = (position + [0.05, 0.0, 0.0]).tolist()
    o.x, o.y, o.z, o.w = quaternion.tolist()
    publishers["target_pose"].publish(target)
    graph.spin_until(lambda: pose.received["on_target_pose"] > counts["target_pose"][0], 5, "the target taken")
    cycles, before = pose.cycles, len(outputs)
    state = JointState(name=list(KR5.joint_names), position=_start_q().tolist())
    state.header.stamp = time_msg(time.time_ns())
    publishers["joint_states"].publish(state)
    graph.spin_until(lambda: pose.cycles > cycles and len(outputs) > before, 5, "a command for the valid state")
    _assert_finite(outputs[before:], "velocity commands")
    assert np.any(np.abs(outputs[-1]) > 0), "a zero command towards a target 5 cm away"
    print(
        f"kinematic_controller fuzz: {sum(s for s, _ in counts.values())} messages in {elapsed:.1f} s "
        f"({sum(s for s, _ in counts.values()) / elapsed:.0f} /s); "
        + ", ".join(f"{t}: {s} sent, {i} invalid" for t, (s, i) in counts.items())
        + f"; pose task {pose.cycles} commands, joint task {joint.cycles}, {len(outputs)} commands heard, none NaN"
    )


# The real executables -----------------------------------------------------------------------
PROCESS_ROUNDS = 300  # per topic, eight topics, unpaced (~360 messages/s from this Python, loaded machine)


@pytest.mark.process
def test_the_node_processes_survive_a_fuzz_of_every_input_topic_and_still_answer(graph, tmp_path):
    """robot_sim (realtime) and kinematic_controller (pose task) as processes, closing the loop,
    while the fuzzer publishes on all eight input topics at once, as fast as it can (drops
    allowed: the counts are bounds). Then both still run, the states are finite, and a valid
    target moves the robot."""
    states: list[np.ndarray] = []
    outputs: list[np.ndarray] = []
    statuses: dict[str, dict[str, str]] = {}
    probe = graph.node("fuzzer")
    probe.create_subscription(
        JointState,
        "joint_states",
        lambda m: m.header.frame_id != FUZZ and states.append(np.concatenate((m.position, m.velocity))),
        1000,
    )
    probe.create_subscription(
        Float64MultiArray,
        "velocity_commands",
        lambda m: m.layout.data_offset != FUZZ_OFFSET and outputs.append(np.array(m.data)),
        1000,
    )
    probe.create_subscription(
        DiagnosticArray,
        "/diagnostics",
        lambda m: statuses.update({s.name: {kv.key: kv.value for kv in s.values} for s in m.status}),
        100,
    )
    kinds = {**{topic: kind for topic, (_, kind) in SIM_TOPICS.items()}, **CONTROLLER_TOPICS}
    publishers = {topic: probe.create_publisher(kind, topic, 100) for topic, kind in kinds.items()}
    commands_ = {
        "robot_sim": ros_args(mode="realtime", robot="kuka_kr5"),
        "kinematic_controller": ros_args(robot="kuka_kr5", task="pose"),
    }
    with running(commands_, tmp_path) as processes:
        try:
            for topic, publisher in publishers.items():
                graph.spin_until(lambda p=publisher: p.get_subscription_count() > 0, 30, f"a subscriber of {topic}")
            graph.spin_until(lambda: states and len(statuses) == 2, 30, "joint_states and both nodes' /diagnostics")
        except AssertionError as failure:
            raise AssertionError(f"{failure}\n{logs(tmp_path)}") from None
        rng = np.random.default_rng(13)
        reachable = _reachable_poses(8, rng)
        streams = {topic: commands(rng, topic, PROCESS_ROUNDS) for topic in SIM_TOPICS if topic != "pose_command"}
        streams["pose_command"] = pose_stamped_messages(rng, reachable, False, PROCESS_ROUNDS)
        streams["joint_states"] = joint_states(rng, PROCESS_ROUNDS)
        streams["reference"] = references(rng, reachable, PROCESS_ROUNDS)
        streams["target_pose"] = pose_stamped_messages(rng, reachable, True, PROCESS_ROUNDS)
        streams["joint_reference"] = joint_references(rng, PROCESS_ROUNDS)
        sent, invalid = Counter(), Counter()
        started = time.monotonic()
        for round_messages in zip(*streams.values(), strict=True):
            for topic, (message, valid) in zip(streams, round_messages, strict=True):
                publishers[topic].publish(message)
                sent[topic] += 1
                invalid[topic] += not valid
            graph.executor.spin_once(timeout_sec=0.0)
        elapsed = time.monotonic() - started
        heard = len(states)
        graph.spin_for(2.5)  # two /diagnostics periods: the counts after the fuzz
        alive = {name: process.exited() for name, process in processes.items()}
        assert all(code is None for code in alive.values()), f"a node died: {alive}\n{logs(tmp_path)}"
        assert len(states) > heard, "robot_sim stopped publishing joint_states"
        _assert_finite(states, "joint states")
        _assert_finite(outputs, "velocity commands")
        sim, controller = statuses["robot_sim"], statuses["kinematic_controller"]
        refused_sim = int(sim["rejected_commands"])
        invalid_sim = sum(invalid[topic] for topic in SIM_TOPICS)
        assert 0 < refused_sim <= invalid_sim, f"robot_sim refused {refused_sim} of {invalid_sim} invalid commands"
        refused = {
            topic: int(controller[f"rejected_{key}"])
            for topic, key in (
                ("joint_states", "joint_states"),
                ("reference", "references"),
                ("target_pose", "target_poses"),
                ("joint_reference", "joint_references"),
            )
        }
        bounds = {
            **{t: invalid[t] for t in ("joint_states", "reference", "target_pose")},
            "joint_reference": sent["joint_reference"],
        }  # the pose task refuses every joint reference
        assert all(0 < refused[t] <= bounds[t] for t in refused), f"refused {refused}, at most {bounds}"

        # Still answering: a target 5 cm from the start pose moves the robot there.
        kinematics = Kinematics(KR5)
        kinematics.update(states[-1][:N])
        pose = kinematics.pose(KR5.frame_id(FRAME))
        target = PoseStamped()
        target.header.frame_id = BASE
        p, o = target.pose.position, target.pose.orientation
        p.x, p.y, p.z = (pose.position + [0.0, 0.05, 0.0]).tolist()
        o.x, o.y, o.z, o.w = pin.Quaternion(pose.rotation).coeffs().tolist()
        before = len(outputs)
        for _ in range(20):  # a few times: a reliable depth-100 queue may still hold fuzz behind it
            publishers["target_pose"].publish(target)
            graph.spin_for(0.05)

        def reached() -> bool:
            kinematics.update(states[-1][:N])
            return (
                float(np.linalg.norm(kinematics.pose(KR5.frame_id(FRAME)).position - pose.position - [0.0, 0.05, 0.0]))
                < 1e-3
            )

        try:
            graph.spin_until(reached, 15, "the robot at the valid target after the fuzz")
        except AssertionError as failure:
            raise AssertionError(f"{failure}\n{logs(tmp_path)}") from None
        _assert_finite(outputs[before:], "velocity commands")
    print(
        f"processes fuzz: {sum(sent.values())} messages in {elapsed:.1f} s ({sum(sent.values()) / elapsed:.0f} /s); "
        f"robot_sim refused {refused_sim} of {invalid_sim} invalid sent; controller refused {refused} of {bounds}; "
        f"both alive, then at a valid target"
    )
