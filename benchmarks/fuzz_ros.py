"""The ROS fuzz of test/test_fuzz_ros.py at full size, in this process: 10,000 hostile messages
per input topic of robot_sim and of kinematic_controller (the pose and the joint task, as in
the test), paced so that DDS drops nothing, with each node's answer time to a valid message
before and after the fuzz.

What it measures, per node (one in-process graph each, one EventsExecutor, as in the test):

- The answer time: `time.perf_counter` around the node's own subscription callback (a thin
  subclass wraps it), for 200 valid messages before the fuzz (after 200 untimed, a warm-up)
  and 200 after it, each sent alone
  and taken before the next is sent, so the executor, DDS and the sender are outside the
  figure and only the node's cycle is in it. robot_sim runs in lockstep, so the callback of a
  valid velocity command (its raw bytes decoded, checked, one sim step, joint_states encoded
  and published) is the whole answer, command to the next joint_states. kinematic_controller:
  the callback of a valid joint_states with a constant target (checked, the control law,
  the command published); the pose task's figure, the joint task's beside it. Median, p99
  and the ratio after / before; "same cycle time" means the median ratio <= 1.5 (this
  machine's noise: the lead's tests run beside it).
- The fuzz: the test's generators (seeded, each message with its verdict from the topic
  contract) make every message before the timed phase (their time is reported apart); then
  they are published with reliable, keep-all publishers, each topic with at most as many
  messages in flight as the subscriber's queue depth (sent - taken, taken counted in the
  node's callbacks; a huge message only once every topic is drained), so no reader's
  keep-last queue can overflow: taken == sent is checked per topic, and the nodes' own
  refusal counters must equal the invalid counts. The rate per topic and in total, and where
  the time went: in the nodes' callbacks (per topic too), in rclpy's executor outside them
  (wait, take, deserialize), in publish (serialize, write), in the sender's loop, on the huge
  messages; and rclpy's serialize/deserialize cost per message of each topic.

Why not 1 kHz per topic: everything here is Python in one process (the GIL: one core), so the
rate is the inverse of the summed per-message costs, not a pacing limit (the executor hardly
waits). 1 kHz on each of four topics is 4,000 messages/s a node, 250 us a message all-in,
while the nodes' own callbacks average 116-390 us a fuzz message as the machine's load varies
(robot_sim: a valid command steps the sim in lockstep, a valid pose command runs the IK,
~500-700 us) and rclpy's take and deserialize 44-240 us (the controller's graph has two nodes
taking every message). A sender in another process would save only publish and its loop
(~15 %). Measured: robot_sim 1,800-3,600 messages/s (450-900 a topic), each controller
1,200-2,400 (300-600 a topic), 0 dropped.

Run alone: python -m benchmarks.fuzz_ros [--count 2000]   (default 10,000 per topic)
"""

from __future__ import annotations

import argparse
import gc
import os
import sys
import time
from collections import Counter, defaultdict
from pathlib import Path
from typing import Any

import benchmarks  # noqa: F401 - isolates ROS before anything starts

ROOT = Path(__file__).resolve().parents[1]
ROUNDS = 10_000
VALID = 200  # valid messages timed before and after the fuzz
SAME_CYCLE = 1.5  # the median answer time after / before at most this: "the same cycle time"
RATE_TARGET = 1000.0  # [messages/s] per node, all its topics together
COLUMNS = [
    ("node", "node"),
    ("topic", "topic"),
    ("sent", "sent"),
    ("invalid", "invalid"),
    ("refused", "refused"),
    ("taken", "taken"),
    ("rate", "msg/s"),
]


def _fuzz_module(rounds: int) -> Any:
    """test/test_fuzz_ros.py, its huge-message spacing set for `rounds` (3 huge per topic)."""
    os.environ["FUZZ_ROUNDS"] = str(rounds)
    sys.path.insert(0, str(ROOT / "test"))
    import test_fuzz_ros

    return test_fuzz_ros


def _timed(base: type, methods: dict[str, str]) -> type:
    """A subclass of base whose callbacks (method -> key) add their duration to `self.spent[key]`,
    and append it to `self.samples[key]` while `self.timing` holds."""

    def wrapped(name: str, key: str):
        original = getattr(base, name)

        def callback(self, *args):
            label = f"{key}:{args[0].value}" if name == "on_command_bytes" else key
            start = time.perf_counter()
            try:
                return original(self, *args)
            finally:
                elapsed = time.perf_counter() - start
                self.spent[label] += elapsed
                if self.timing:
                    self.samples[label].append(elapsed)

        return callback

    def __init__(self, **kwargs):
        self.spent, self.samples, self.timing = Counter(), defaultdict(list), False
        base.__init__(self, **kwargs)

    namespace = {"__init__": __init__, **{name: wrapped(name, key) for name, key in methods.items()}}
    return type(f"Timed{base.__name__}", (base,), namespace)


def _reliable_keep_all() -> Any:
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE, depth=1)


def _depths(nodes: list, topic: str) -> int:
    """The smallest queue depth of the nodes' subscriptions to topic."""
    depths = [s.qos_profile.depth for node in nodes for s in node.subscriptions if s.topic_name.endswith("/" + topic)]
    return max(min(depths), 1)


def _answer_times(graph, publish, taken, samples: list, messages: list) -> list[float]:
    """Each message alone, taken before the next; the callback durations [s] it added.

    The benchmark's own heap (the pre-generated fuzz, up to 80,000 messages) is collected and
    frozen first, so that a full collection of it does not land in a node's callback; the
    collector stays on for what the node itself makes."""
    first = len(samples)
    gc.collect()
    gc.freeze()
    try:
        for message in messages:
            count = taken()
            publish(message)
            graph.spin_until(lambda c=count: taken() > c, 5.0, "a valid message taken")
    finally:
        gc.unfreeze()
    return samples[first:]


def _conversion_us(kind_messages: dict[str, list], huge, sample: int = 300) -> dict[str, tuple[float, float]]:
    """rclpy's cost per message [us] of each topic's messages (the first `sample`, no huge one):
    serialize (what publish does before writing) and deserialize (what a take does before the
    callback), means."""
    from rclpy.serialization import deserialize_message, serialize_message

    costs = {}
    for topic, messages in kind_messages.items():
        chosen = [m for index, m in enumerate(messages[: sample + 3]) if not huge(index)][:sample]
        kind = type(chosen[0])
        start = time.perf_counter()
        data = [serialize_message(m) for m in chosen]
        middle = time.perf_counter()
        for item in data:
            deserialize_message(item, kind)
        end = time.perf_counter()
        costs[topic] = ((middle - start) / len(chosen) * 1e6, (end - middle) / len(chosen) * 1e6)
    return costs


def _stats(seconds: list[float]) -> dict[str, float]:
    import numpy as np

    values = np.asarray(seconds) * 1e6
    return {"median_us": float(np.median(values)), "p99_us": float(np.percentile(values, 99)), "count": len(values)}


def _paced(graph, publishers: dict, messages: dict, taken, windows: dict, huge) -> dict[str, Any]:
    """Publish every topic's messages, at most windows[topic] in flight; wait for all taken."""
    sent = Counter()
    clock = time.perf_counter
    publish_s = spin_s = huge_s = huge_started = 0.0
    spins = 0
    topics = list(messages)
    started = clock()
    deadline = time.monotonic() + 20.0

    def drained() -> bool:
        return all(taken(topic) == sent[topic] for topic in topics)

    alone = False  # a huge message is in flight: nothing else until it is taken
    while True:
        progressed = False
        if alone and drained():
            alone = False
            huge_s += clock() - huge_started
        for topic in topics:
            queue, window = messages[topic], windows[topic]
            while not alone and sent[topic] < len(queue) and sent[topic] - taken(topic) < window:
                if huge(sent[topic]):
                    if not drained():
                        break
                    alone, huge_started = True, clock()
                t0 = clock()
                publishers[topic].publish(queue[sent[topic]])
                publish_s += clock() - t0
                sent[topic] += 1
                progressed = True
        if progressed:
            deadline = time.monotonic() + 20.0
        if all(sent[t] == len(messages[t]) for t in topics) and drained():
            break
        if time.monotonic() > deadline:
            raise AssertionError(
                f"the nodes stopped taking messages: {dict(sent)} sent, " + str({t: taken(t) for t in topics})
            )
        t0 = clock()
        graph.executor.spin_once(timeout_sec=0.05)
        spin_s += clock() - t0
        spins += 1
    return {
        "seconds": clock() - started,
        "publish_s": publish_s,
        "spin_s": spin_s,
        "spins": spins,
        "sent": dict(sent),
        "huge_s": huge_s,
    }


def _generate(streams: dict) -> tuple[dict, dict, float]:
    started = time.perf_counter()
    messages, invalid = {}, {}
    for topic, stream in streams.items():
        pairs = list(stream)
        messages[topic] = [m for m, _ in pairs]
        invalid[topic] = sum(not valid for _, valid in pairs)
    return messages, invalid, time.perf_counter() - started


def _finite(raw: list[bytes], kind: type, field: str | tuple[str, ...]) -> tuple[int, int]:
    """(messages, those with a NaN or inf) among raw CDR messages of kind."""
    import numpy as np
    from rclpy.serialization import deserialize_message

    fields = (field,) if isinstance(field, str) else field
    bad = 0
    for data in raw:
        message = deserialize_message(data, kind)
        bad += not all(np.all(np.isfinite(np.asarray(getattr(message, f), dtype=float))) for f in fields)
    return len(raw), bad


def _sim(fuzz, rounds: int) -> dict[str, Any]:
    import numpy as np
    from graph import Graph
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray

    from control_core.simulation.simulator import Interface

    Sim = _timed(fuzz.CountingSim, {"on_command_bytes": "command", "on_pose_command": "pose"})
    topics = fuzz.SIM_TOPICS
    with Graph() as graph:
        sim = graph.add(Sim, mode="lockstep", dt=0.01, robot="kuka_kr5")
        probe = graph.node("fuzzer")
        states: list[bytes] = []
        probe.create_subscription(JointState, "joint_states", states.append, 1000, raw=True)
        publishers = {t: probe.create_publisher(kind, t, _reliable_keep_all()) for t, (_, kind) in topics.items()}
        for topic, publisher in publishers.items():
            graph.spin_until(lambda p=publisher: p.get_subscription_count() > 0, 10, f"robot_sim on {topic}")
        graph.spin_until(lambda: states, 10, "joint_states")
        rng = np.random.default_rng(11)
        reachable = fuzz._reachable_poses(8, rng)
        streams = {t: fuzz.commands(rng, t, rounds) for t in topics if t != "pose_command"}
        streams["pose_command"] = fuzz.pose_stamped_messages(rng, reachable, False, rounds)
        messages, invalid, generation_s = _generate(streams)
        conversion = _conversion_us(messages, fuzz._huge)

        def taken(topic: str) -> int:
            return sim.received["on_pose_command" if topic == "pose_command" else f"on_command:{topics[topic][0]}"]

        def valid_commands(count: int) -> list:
            limit = np.asarray(fuzz.KR5.velocity_limit)
            return [Float64MultiArray(data=(rng.uniform(-0.2, 0.2, fuzz.N) * limit).tolist()) for _ in range(count)]

        def answer() -> list[float]:
            sim.timing = True
            steps = sim.sim.steps
            times = _answer_times(
                graph,
                publishers["velocity_commands"].publish,
                lambda: taken("velocity_commands"),
                sim.samples["command:velocity"],
                valid_commands(VALID),
            )
            sim.timing = False
            assert sim.sim.steps - steps == VALID, "a valid command did not step the sim"
            return times

        answer()  # a warm-up, untimed: first calls fill caches and log the interface change
        control = answer()  # two phases with no fuzz between them: the noise of the ratio
        before = answer()
        start_counts = {t: taken(t) for t in topics}
        spent = Counter(sim.spent)
        windows = {t: _depths([sim], t) for t in topics}
        refused_before = {t: sim.sim.counters[Interface(topics[t][0])].rejected for t in topics}
        run = _paced(graph, publishers, messages, lambda t: taken(t) - start_counts[t], windows, fuzz._huge)
        by_label = Counter(sim.spent) - spent
        callbacks_s = sum(by_label.values())
        labels = {t: "pose" if t == "pose_command" else f"command:{topics[t][0]}" for t in topics}
        by_topic = {t: by_label[labels[t]] / len(messages[t]) * 1e6 for t in topics}
        fuzz_taken = {t: taken(t) - start_counts[t] for t in topics}
        refused = {t: sim.sim.counters[Interface(topics[t][0])].rejected - refused_before[t] for t in topics}
        after = answer()
        graph.spin_for(0.2)
        assert not sim.escaped, f"exceptions escaped robot_sim's callbacks: {sim.escaped[:3]}"
        rows = []
        for topic in topics:
            rows.append(
                {
                    "node": "robot_sim",
                    "topic": topic,
                    "sent": run["sent"][topic],
                    "invalid": invalid[topic],
                    "refused": refused[topic],
                    "taken": fuzz_taken[topic],
                }
            )
        heard, nan = _finite(states, JointState, ("position", "velocity", "effort"))
    return {
        "rows": rows,
        "run": run,
        "windows": windows,
        "generation_s": generation_s,
        "conversion": conversion,
        "callbacks_s": callbacks_s,
        "by_topic": by_topic,
        "control": control,
        "before": before,
        "after": after,
        "published": f"{heard} joint_states heard, {nan} with NaN or inf",
        "bad_output": nan,
    }


def _controller(fuzz, rounds: int) -> dict[str, Any]:
    import numpy as np
    from geometry_msgs.msg import PoseStamped
    from graph import Graph, parameters
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    from ros_adapters.messages import time_msg

    Controller = _timed(fuzz.CountingController, {name: name for name in fuzz.CALLBACKS.values()})
    topics = fuzz.CONTROLLER_TOPICS
    with Graph() as graph:
        pose = graph.add(Controller, robot="kuka_kr5", task="pose")
        joint = Controller(context=graph.context, parameter_overrides=parameters(robot="kuka_kr5", task="joint"))
        graph.nodes.append(joint)
        graph.executor.add_node(joint)
        nodes = [pose, joint]
        probe = graph.node("fuzzer")
        outputs: list[bytes] = []
        probe.create_subscription(Float64MultiArray, "velocity_commands", outputs.append, 1000, raw=True)
        publishers = {t: probe.create_publisher(kind, t, _reliable_keep_all()) for t, kind in topics.items()}
        for topic, publisher in publishers.items():
            graph.spin_until(lambda p=publisher: p.get_subscription_count() == 2, 10, f"both controllers on {topic}")
        graph.spin_until(lambda: probe.count_publishers("velocity_commands") == 2, 10, "both controllers' outputs")
        rng = np.random.default_rng(12)
        reachable = fuzz._reachable_poses(8, rng)
        streams = {
            "joint_states": fuzz.joint_states(rng, rounds),
            "reference": fuzz.references(rng, reachable, rounds),
            "target_pose": fuzz.pose_stamped_messages(rng, reachable, True, rounds),
            "joint_reference": fuzz.joint_references(rng, rounds),
        }
        messages, invalid, generation_s = _generate(streams)
        conversion = _conversion_us(messages, fuzz._huge)

        def taken(topic: str) -> int:
            return min(node.received[fuzz.CALLBACKS[topic]] for node in nodes)

        q0 = fuzz._start_q()
        position, quaternion = reachable[0]
        target = PoseStamped()
        target.header.frame_id = fuzz.BASE
        p, o = target.pose.position, target.pose.orientation
        p.x, p.y, p.z = (position + [0.05, 0.0, 0.0]).tolist()
        o.x, o.y, o.z, o.w = quaternion.tolist()
        joint_target = JointTrajectory(
            joint_names=list(fuzz.KR5.joint_names), points=[JointTrajectoryPoint(positions=(q0 + 0.1).tolist())]
        )

        keys = {"joint_states": "joint_states", "reference": "references", "target_pose": "target_poses"}
        keys["joint_reference"] = "joint_references"

        def rejections(node) -> Counter:
            values = {kv.key: kv.value for kv in node.diagnostics.status().values}
            return Counter({topic: int(values[f"rejected_{key}"]) for topic, key in keys.items()})

        def valid_states(count: int) -> list:
            states = []
            for _ in range(count):
                state = JointState(
                    name=list(fuzz.KR5.joint_names), position=(q0 + rng.uniform(-0.05, 0.05, fuzz.N)).tolist()
                )
                state.header.stamp = time_msg(time.time_ns())
                states.append(state)
            return states

        def answer() -> tuple[list[float], list[float], int, int]:
            for topic, message in (("target_pose", target), ("joint_reference", joint_target)):
                count = taken(topic)
                publishers[topic].publish(message)
                graph.spin_until(lambda t=topic, c=count: taken(t) > c, 5, f"the {topic} taken")
            cycles = pose.cycles, joint.cycles
            for node in nodes:
                node.timing = True
            times = _answer_times(
                graph,
                publishers["joint_states"].publish,
                lambda: taken("joint_states"),
                pose.samples["on_joint_states"],
                valid_states(VALID),
            )
            for node in nodes:
                node.timing = False
            joint_times = joint.samples["on_joint_states"][-VALID:]
            return times, joint_times, pose.cycles - cycles[0], joint.cycles - cycles[1]

        answer()  # a warm-up, untimed
        control, joint_control, *_ = answer()  # two phases with no fuzz between them: the noise of the ratio
        before, joint_before, pose_cycles_before, joint_cycles_before = answer()
        start_counts = {t: taken(t) for t in topics}
        spent = [Counter(node.spent) for node in nodes]
        windows = {t: _depths(nodes, t) for t in topics}
        refused_before = [rejections(node) for node in nodes]
        run = _paced(graph, publishers, messages, lambda t: taken(t) - start_counts[t], windows, fuzz._huge)
        by_label = sum((Counter(node.spent) - s for node, s in zip(nodes, spent, strict=True)), Counter())
        callbacks_s = sum(by_label.values())
        by_topic = {t: by_label[fuzz.CALLBACKS[t]] / len(messages[t]) * 1e6 for t in topics}  # both nodes
        fuzz_taken = [{t: node.received[fuzz.CALLBACKS[t]] - start_counts[t] for t in topics} for node in nodes]
        refused = [rejections(node) - r for node, r in zip(nodes, refused_before, strict=True)]
        after, joint_after, pose_cycles_after, joint_cycles_after = answer()
        graph.spin_for(0.2)
        for node in nodes:
            assert not node.escaped, f"exceptions escaped a controller's callbacks: {node.escaped[:3]}"
        # What each refused during the fuzz: the invalid messages of its own topics, every message of the other's.
        own = {pose: ("joint_states", "reference", "target_pose"), joint: ("joint_states", "joint_reference")}
        rows = []
        for index, node in enumerate(nodes):
            for topic in topics:
                rows.append(
                    {
                        "node": f"controller ({node.parameter_values['task']})",
                        "topic": topic,
                        "sent": run["sent"][topic],
                        "invalid": invalid[topic] if topic in own[node] else run["sent"][topic],
                        "refused": refused[index][topic],
                        "taken": fuzz_taken[index][topic],
                    }
                )
        heard, nan = _finite(outputs, Float64MultiArray, "data")
    return {
        "rows": rows,
        "run": run,
        "windows": windows,
        "generation_s": generation_s,
        "conversion": conversion,
        "callbacks_s": callbacks_s,
        "by_topic": by_topic,
        "control": control,
        "before": before,
        "after": after,
        "joint_control": joint_control,
        "joint_before": joint_before,
        "joint_after": joint_after,
        "cycles": (pose_cycles_before, pose_cycles_after, joint_cycles_before, joint_cycles_after),
        "published": f"{heard} velocity commands heard, {nan} with NaN or inf",
        "bad_output": nan,
    }


def _answer_line(what: str, control: list[float], before: list[float], after: list[float]) -> tuple[str, dict]:
    c, b, a = _stats(control), _stats(before), _stats(after)
    ratio = {"median": a["median_us"] / b["median_us"], "p99": a["p99_us"] / b["p99_us"]}
    noise = {"median": b["median_us"] / c["median_us"], "p99": b["p99_us"] / c["p99_us"]}
    line = (
        f"{what} answer time (its callback), {b['count']} valid before / {a['count']} after: median "
        f"{b['median_us']:.0f} -> {a['median_us']:.0f} us (x{ratio['median']:.2f}), p99 {b['p99_us']:.0f} -> "
        f"{a['p99_us']:.0f} us (x{ratio['p99']:.2f}); two phases before it, no fuzz between: median "
        f"{c['median_us']:.0f} -> {b['median_us']:.0f} us (x{noise['median']:.2f}), p99 x{noise['p99']:.2f}"
    )
    return line, {"control": c, "before": b, "after": a, "ratio": ratio, "noise": noise}


def _notes(name: str, result: dict[str, Any], total: int, rate: float, dropped: int, mismatched: list) -> list[str]:
    run_, seconds = result["run"], result["run"]["seconds"]
    callbacks, spin, publish = result["callbacks_s"], run_["spin_s"], run_["publish_s"]
    conversion = ", ".join(f"{t} {a:.0f}/{b:.0f}" for t, (a, b) in result["conversion"].items())
    return [
        f"{name}: {total} messages in {seconds:.1f} s = {rate:.0f} msg/s; in flight at most {result['windows']}; "
        f"{dropped} dropped; refused != invalid on {mismatched or 'no topic'}; {result['published']}",
        f"  where the time went: node callbacks {callbacks:.1f} s ({callbacks / total * 1e6:.0f} us/msg), "
        f"rclpy's executor outside them {spin - callbacks:.1f} s ({(spin - callbacks) / total * 1e6:.0f} us/msg, "
        f"{run_['spins']} spin_once), publish {publish:.1f} s ({publish / total * 1e6:.0f} us/msg), "
        f"sender loop {seconds - publish - spin:.1f} s; the huge messages (3 a topic) {run_['huge_s']:.1f} s, "
        f"without them {(total - 3 * len(run_['sent'])) / (seconds - run_['huge_s']):.0f} msg/s",
        f"  generated before the timed phase in {result['generation_s']:.1f} s "
        f"({result['generation_s'] / total * 1e6:.0f} us/msg); rclpy serialize/deserialize [us/msg]: {conversion}",
        "  node callbacks per message of each topic [us]: "
        + ", ".join(f"{t} {us:.0f}" for t, us in result["by_topic"].items()),
    ]


def run(rounds: int = ROUNDS) -> dict[str, Any]:
    from benchmarks.report import target

    fuzz = _fuzz_module(rounds)
    rows, notes, targets, answers = [], [], [], {}
    for name, measure in (("robot_sim", _sim), ("kinematic_controller", _controller)):
        result = measure(fuzz, rounds)
        seconds = result["run"]["seconds"]
        for row in result["rows"]:
            row["rate"] = row["sent"] / seconds
        rows += result["rows"]
        total = sum(result["run"]["sent"].values())
        rate = total / seconds
        dropped = sum(r["sent"] - r["taken"] for r in result["rows"])
        mismatched = [f"{r['node']} {r['topic']}" for r in result["rows"] if r["refused"] != r["invalid"]]
        notes += _notes(name, result, total, rate, dropped, mismatched)
        if name == "robot_sim":
            line, answers[name] = _answer_line(
                "robot_sim (lockstep)", result["control"], result["before"], result["after"]
            )
            notes.append("  " + line)
        else:
            line, answers[name] = _answer_line(
                "controller, pose task", result["control"], result["before"], result["after"]
            )
            notes.append("  " + line)
            line, answers[f"{name} (joint task)"] = _answer_line(
                "controller, joint task", result["joint_control"], result["joint_before"], result["joint_after"]
            )
            notes.append("  " + line)
            notes.append(
                f"  commands in the timed phases (pose before, after; joint before, after): {result['cycles']}"
            )
        failures = dropped + len(mismatched) + result["bad_output"]
        median_ratio = answers[name]["ratio"]["median"]
        targets += [
            target(f"{name} fuzz rate, all its topics", rate, RATE_TARGET, "msg/s", at_most=False),
            target(f"{name} dropped, miscounted or NaN", failures, 0, "", at_most=True),
            target(f"{name} answer time after / before, median", median_ratio, SAME_CYCLE, "x", at_most=True),
        ]
    return {
        "title": f"Fuzz through ROS: {rounds} messages per input topic, paced, none dropped; answer time before/after",
        "columns": COLUMNS,
        "rows": rows,
        "targets": targets,
        "answers": answers,
        "notes": notes,
    }


if __name__ == "__main__":
    from benchmarks.report import render

    parser = argparse.ArgumentParser(prog="python -m benchmarks.fuzz_ros", description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=ROUNDS, help=f"messages per topic (default {ROUNDS})")
    print(render(run(parser.parse_args().count)))
