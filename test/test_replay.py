"""bag_play as a test tool: a recorded lockstep run replays bit for bit; bag_play as a node."""

from __future__ import annotations

import time

import numpy as np
import pytest
from graph import Graph
from rclpy.serialization import deserialize_message
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String
from trajectory_msgs.msg import MultiDOFJointTrajectory

from graph_tools.examples import EXAMPLES
from graph_tools.recording.bag_play import BagMessage, BagPlayer, bag_messages
from graph_tools.recording.bag_record import BagRecorder
from kinematic_controller.node import KinematicControllerNode
from robot_sim.node import RobotSimNode
from ros_adapters.messages import reference_samples, time_ns
from task_publishers.circle import CirclePublisherNode

EXAMPLE = EXAMPLES["example2_linear"]  # the circle
CYCLES = 300  # of its 1200: 3 s of the circle
BURST = 5  # messages published between spins: the controller's subscriptions keep 10
TYPESTORE = get_typestore(Stores.ROS2_JAZZY)


def sample_times(message: BagMessage) -> list[int]:
    """The sample times of a /reference message."""
    return [t for t, _ in reference_samples(deserialize_message(message.data, MultiDOFJointTrajectory))]


def state_stamp(message) -> int:
    return time_ns(deserialize_message(message.data, JointState).header.stamp)


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """Example 2 for CYCLES lockstep steps, recorded; the states and commands the bag holds."""
    bag = tmp_path_factory.mktemp("replay") / "bag"
    with Graph() as graph:
        recorder = graph.add(BagRecorder, output=str(bag), use_sim_time=True)
        sim = graph.add(RobotSimNode, mode="lockstep", enforce_joint_limits=False, **EXAMPLE.sim)
        graph.spin_until(lambda: all(recorder.matched(t) for t in ("joint_states", "/clock")), 10, "the sim's topics")
        controller = graph.add(KinematicControllerNode, use_sim_time=True, **EXAMPLE.controller)
        graph.spin_until(
            lambda: all(recorder.matched(t) for t in ("task_error", "velocity_commands")), 10, "the controller's topics"
        )
        # A publisher of `reference` first, so the recorder has the topic before the stream starts.
        graph.node("placeholder").create_publisher(MultiDOFJointTrajectory, "reference", 10)
        graph.spin_until(lambda: recorder.matched("reference"), 10, "the reference topic")
        circle = graph.add(CirclePublisherNode, use_sim_time=True, **EXAMPLE.publisher_parameters)
        start = time.monotonic()
        graph.spin_until(lambda: sim.sim.steps >= CYCLES, 60, f"{CYCLES} lockstep steps")
        seconds = time.monotonic() - start
        graph.executor.remove_node(controller)
        graph.executor.remove_node(circle)
        graph.spin_until(
            lambda: (
                recorder.recorded("velocity_commands")
                == controller.cycles + controller.command_publisher.repeated_answers
                and recorder.recorded("reference") == circle.published
            ),
            10,
            "every command and reference to be recorded",
        )
        states = recorder.recorded("joint_states")
        graph.spin_until(lambda: recorder.recorded("joint_states") >= states + 1, 10, "the sim's repeated last state")
        recorder.close()
        steps, dt_ns, cycles = sim.sim.steps, sim.sim.dt_ns, controller.cycles
    messages = list(bag_messages(bag))
    positions: dict[int, np.ndarray] = {}
    for message in messages:
        if message.topic == "/joint_states":
            state = deserialize_message(message.data, JointState)
            positions.setdefault(time_ns(state.header.stamp), np.array(state.position))
    answers = [deserialize_message(m.data, Float64MultiArray) for m in messages if m.topic == "/velocity_commands"]
    commands = [np.array(answer.data) for answer in answers if not answer.layout.dim]  # not the marked repeats
    references = [m for m in messages if m.topic == "/reference"]
    print(f"recorded {steps} steps in {seconds:.2f} s: {len(messages)} messages, {len(references)} references")
    assert sorted(positions) == [k * dt_ns for k in range(steps + 1)]  # every state, q_0 to q_N
    assert len(commands) == cycles >= CYCLES
    assert sorted({t for m in references for t in sample_times(m)}) == [
        k * dt_ns for k in range(len(set(t for m in references for t in sample_times(m))))
    ]  # the stream from t = 0, no gaps
    return {"bag": bag, "positions": positions, "commands": commands, "dt_ns": dt_ns, "steps": steps}


def wait_for_subscribers(graph, player, count=1):
    graph.spin_until(
        lambda: all(p.get_subscription_count() >= count for p in player.publishers_by_topic.values()),
        10,
        f"subscribers of {sorted(player.publishers_by_topic)}",
    )


def feed_references(graph, player, controller):
    """Publish every reference of the bag in bursts, each spun until the controller holds it."""
    times: set[int] = set()
    while not player.at_end:
        for message in player.publish_next(BURST):
            times.update(sample_times(message))
        # the controller forgets the samples before the state it answered last
        graph.spin_until(
            lambda: len(controller.references) + max(controller.cycles - 1, 0) >= len(times),
            10,
            f"the controller to hold {len(times)} reference samples",
        )
    return times


def test_replayed_references_drive_a_fresh_sim_to_the_same_states(graph, recorded):
    dt_ns = recorded["dt_ns"]
    states: dict[int, np.ndarray] = {}
    monitor = graph.node("monitor")
    monitor.create_subscription(
        JointState, "joint_states", lambda m: states.setdefault(time_ns(m.header.stamp), np.array(m.position)), 1000
    )
    sim = graph.add(RobotSimNode, mode="lockstep", enforce_joint_limits=False, **EXAMPLE.sim)
    graph.spin_until(lambda: 0 in states, 10, "the sim's first state")  # the monitor misses nothing after
    controller = graph.add(KinematicControllerNode, use_sim_time=True, **EXAMPLE.controller)
    player = graph.add(BagPlayer, bag=str(recorded["bag"]), topics=["reference"], autoplay=False)
    wait_for_subscribers(graph, player)
    start = time.monotonic()
    times = feed_references(graph, player, controller)
    # the command for the last reference's time steps the sim once more; it then waits for a reference never sent
    last = max(times) // dt_ns + 1
    graph.spin_until(lambda: sim.sim.steps == last and last * dt_ns in states, 30, f"{last} lockstep steps")
    print(f"replayed {player.published} references: {last} steps in {time.monotonic() - start:.2f} s")
    assert last >= recorded["steps"]
    for stamp, positions in sorted(recorded["positions"].items()):
        assert np.array_equal(states[stamp], positions), f"the state at {stamp} ns differs"
    assert len(recorded["positions"]) == recorded["steps"] + 1


def test_replayed_states_drive_a_fresh_controller_to_the_same_commands(graph, recorded):
    commands: list[np.ndarray] = []
    repeats: list[np.ndarray] = []  # answers sent again to the bag's repeated states, marked (ros_adapters.lockstep)

    def on_command(message: Float64MultiArray) -> None:
        (repeats if message.layout.dim else commands).append(np.array(message.data))

    monitor = graph.node("monitor")
    monitor.create_subscription(Float64MultiArray, "velocity_commands", on_command, 1000)
    controller = graph.add(KinematicControllerNode, use_sim_time=True, **EXAMPLE.controller)
    references = graph.add(BagPlayer, bag=str(recorded["bag"]), topics=["reference"], autoplay=False)
    states = graph.add(BagPlayer, bag=str(recorded["bag"]), topics=["joint_states", "/clock"], autoplay=False)
    wait_for_subscribers(graph, references)
    wait_for_subscribers(graph, states)
    graph.spin_until(lambda: controller.command_publisher.get_subscription_count() >= 1, 10, "the monitor")
    start = time.monotonic()
    times = feed_references(graph, references, controller)
    answered: set[int] = set()
    while not states.at_end:
        for message in states.publish_next(BURST):
            if message.topic == "/joint_states" and (stamp := state_stamp(message)) in times:
                answered.add(stamp)
        graph.spin_until(lambda: controller.cycles == len(answered), 10, f"{len(answered)} commands")
    graph.spin_until(
        lambda: len(commands) == controller.cycles and len(repeats) == controller.command_publisher.repeated_answers,
        10,
        "every command",
    )
    print(
        f"replayed {states.published} states and clocks: {len(commands)} commands ({len(repeats)} repeated answers) "
        f"in {time.monotonic() - start:.2f} s"
    )
    expected = recorded["commands"]
    # the recorded controller was stopped before it answered the last state; this one answers it
    assert len(commands) - len(expected) in (0, 1)
    for index, command in enumerate(expected):
        assert np.array_equal(commands[index], command), f"command {index} differs"


# bag_play as a node -----------------------------------------------------------------------------
def write_small_bag(path, with_clock=False):
    """10 strings on /chatter 0.1 s apart, 5 on /other, and (optionally) a bogus /clock."""
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        chatter = writer.add_connection("/chatter", "std_msgs/msg/String", typestore=TYPESTORE)
        other = writer.add_connection("/other", "std_msgs/msg/String", typestore=TYPESTORE)
        String_ = TYPESTORE.types["std_msgs/msg/String"]
        start = 1_000_000_000_000
        for index in range(10):
            writer.write(
                chatter,
                start + index * 100_000_000,
                TYPESTORE.serialize_cdr(String_(data=f"c{index}"), "std_msgs/msg/String"),
            )
        for index in range(5):
            writer.write(
                other,
                start + index * 200_000_000 + 50_000_000,
                TYPESTORE.serialize_cdr(String_(data=f"o{index}"), "std_msgs/msg/String"),
            )
        if with_clock:
            clock = writer.add_connection("/clock", "rosgraph_msgs/msg/Clock", typestore=TYPESTORE)
            Clock_ = TYPESTORE.types["rosgraph_msgs/msg/Clock"]
            Time_ = TYPESTORE.types["builtin_interfaces/msg/Time"]
            writer.write(
                clock,
                start,
                TYPESTORE.serialize_cdr(Clock_(clock=Time_(sec=12345, nanosec=0)), "rosgraph_msgs/msg/Clock"),
            )
    return start


def listen(graph, topics):
    heard: list[tuple[str, str, float]] = []
    node = graph.node("listener")
    for topic in topics:
        node.create_subscription(String, topic, lambda m, t=topic: heard.append((t, m.data, time.monotonic())), 100)
    return heard


def test_bag_play_keeps_order_and_spacing_at_rate_10(graph, tmp_path):
    write_small_bag(tmp_path / "bag")
    heard = listen(graph, ["/chatter", "/other"])
    player = graph.add(BagPlayer, bag=str(tmp_path / "bag"), rate=10.0, progress_period=0.02)
    graph.spin_until(lambda: player.finished, 10, "the end of the bag")
    graph.spin_until(lambda: len(heard) == 15, 5, "all 15 messages")
    # The player was built before the listener matched? It starts on its first tick; the
    # listener existed first, so every message is heard.
    assert [d for t, d, _ in heard if t == "/chatter"] == [f"c{i}" for i in range(10)]
    assert [d for t, d, _ in heard if t == "/other"] == [f"o{i}" for i in range(5)]
    chatter = [w for t, _, w in heard if t == "/chatter"]
    spacing = np.diff(chatter)
    assert np.all(spacing >= 0)
    assert 0.003 < np.median(spacing) < 0.1  # 0.1 s of bag time at rate 10: ~0.01 s
    assert 0.04 < chatter[-1] - chatter[0] < 2.0  # ~0.09 s
    assert player.published == 15 and player.progress == 1.0


def test_bag_play_plays_only_the_topics_asked_for_and_its_own_clock(graph, tmp_path):
    start = write_small_bag(tmp_path / "bag", with_clock=True)
    heard = listen(graph, ["/chatter", "/other"])
    clocks: list[int] = []
    graph.node("clock_listener").create_subscription(Clock, "/clock", lambda m: clocks.append(time_ns(m.clock)), 100)
    player = graph.add(BagPlayer, bag=str(tmp_path / "bag"), rate=10.0, topics=["other", "/clock"], clock=True)
    assert sorted(player.publishers_by_topic) == ["/other"]  # the bag's /clock gives way to the player's
    graph.spin_until(lambda: player.finished, 10, "the end of the bag")
    graph.spin_until(lambda: len(heard) == 5, 5, "the 5 messages of /other")
    graph.spin_for(0.1)
    assert [d for _, d, _ in heard] == [f"o{i}" for i in range(5)]
    assert clocks and all(start <= c <= start + 900_000_000 for c in clocks)  # the bag's time, not 12345 s
    assert clocks == sorted(clocks)
    for index in range(5):  # each message went out after a /clock at its own time
        assert start + index * 200_000_000 + 50_000_000 in clocks


def test_bag_play_steps_by_hand_and_loops(graph, tmp_path):
    start = write_small_bag(tmp_path / "bag")
    player = graph.add(BagPlayer, bag=str(tmp_path / "bag"), topics=["chatter"], autoplay=False, start_offset=0.25)
    assert [m.time_ns - start for m in player.play_until(start + 500_000_000)] == [3e8, 4e8, 5e8]
    assert len(player.publish_next(100)) == 4 and player.at_end
    looping = graph.add(BagPlayer, bag=str(tmp_path / "bag"), topics=["chatter"], rate=100.0, loop=True)
    graph.spin_until(lambda: looping.loops >= 2, 10, "two loops")
    assert looping.published >= 20


def test_bag_play_refuses_a_missing_bag(graph, tmp_path):
    with pytest.raises(ValueError, match="does not exist"):
        graph.add(BagPlayer, bag=str(tmp_path / "nothing"))


def test_bag_play_progress_bar_counts_the_bags_seconds_to_its_end(graph, tmp_path, capsys):
    write_small_bag(tmp_path / "bag")  # 0.9 s of bag time
    player = graph.add(BagPlayer, bag=str(tmp_path / "bag"), rate=10.0, start_offset=0.25, progress_bar="on")
    assert player.bar is not None and player.bar.total == pytest.approx(0.65)
    graph.spin_until(lambda: player.finished, 10, "the end of the bag")
    assert player.bar.n == pytest.approx(player.bar.total), "the bar ends at the bag's duration"
    assert "0.7/0.7 s of the bag" in capsys.readouterr().err


@pytest.mark.parametrize("setting", ["off", "auto"])  # auto: pytest's stderr is no terminal
def test_bag_play_without_a_progress_bar_logs_its_progress(graph, tmp_path, capsys, setting):
    write_small_bag(tmp_path / "bag")
    player = graph.add(BagPlayer, bag=str(tmp_path / "bag"), rate=10.0, progress_bar=setting)
    assert player.bar is None
    graph.spin_until(lambda: player.finished, 10, "the end of the bag")
    assert "s of the bag" not in capsys.readouterr().err
