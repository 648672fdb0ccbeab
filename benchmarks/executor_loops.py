"""The cheapest main loop for the hot path: EventsExecutor vs a direct wait-set loop, message objects vs codecs.

A sim-like pair turns around as fast as it can, the lockstep transport floor: the "sim"
publishes joint_states (KR5, 6 joints: name, position, velocity, effort), the responder
answers each with a 6-value velocity_commands, and the sim's answer to a command is its
next joint_states (no physics: the loop and the messages only). Per case:
- loop `events`: rclpy.experimental.EventsExecutor, `spin_once(timeout_sec)` in a loop (what
  the nodes run today); `waitset`: one `_rclpy.WaitSet` holding the hot subscriptions,
  filled and waited on per turn, then `take_message` and the callback called directly, the
  way SingleThreadedExecutor builds its wait set (rclpy/executors.py
  `_wait_for_ready_callbacks`) without its generators, tasks and handle bookkeeping;
  `wait_set_executor`: ros_adapters.wait_set_executor.WaitSetExecutor, the same wait-set
  loop grown into a full Executor (timers, services, QoS events, tasks);
  `single`: SingleThreadedExecutor, for reference;
- messages `objects`: rclpy message classes (the sim refills one JointState and publishes it,
  the responder reads `position` and publishes a new Float64MultiArray, as today);
  `codecs`: raw subscriptions and bytes from ros_adapters.codecs (decode the state, encode
  the command into a preallocated buffer);
- one process (both nodes in one Context, one loop) or two processes (the responder in a
  child process running the same loop and messages).
Timed: CYCLES turns after WARMUP, wall time per turn (median of REPETITIONS fresh runs,
interleaved), the p99 of single turns, and the CPU time of this process per turn (both
sides in one process; the sim side alone across two).

Run alone: python -m benchmarks.executor_loops. The child process runs this file by path
(`--responder LOOP MESSAGES`), so that it does not import the `benchmarks` package, which
would reserve another ROS domain: it inherits this process's ROS_DOMAIN_ID.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.experimental import EventsExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.subscription import Subscription
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from ros_adapters.codecs import (
    Float64MultiArrayEncoder,
    JointStateDecoder,
    JointStateEncoder,
    Stamp,
    decode_float64_multi_array,
)
from ros_adapters.wait_set_executor import WaitSetExecutor

JOINTS = [f"joint_{index}" for index in range(1, 7)]
DT_NS = 10_000_000
WARMUP = 200
CYCLES = 3000
REPETITIONS = 3
SPIN_TIMEOUT = 0.05
RESEND_AFTER = 0.2  # s without a command during start-up: the first state was lost to discovery
STARTUP_TIMEOUT = 30.0
RUN_TIMEOUT = 60.0
LOOPS = ("events", "waitset", "wait_set_executor", "single")
MESSAGES = ("objects", "codecs")
CASES = [
    ("events", "objects"),
    ("events", "codecs"),
    ("waitset", "objects"),
    ("waitset", "codecs"),
    ("wait_set_executor", "objects"),
    ("wait_set_executor", "codecs"),
    ("single", "objects"),
]

COLUMNS = [
    ("label", "loop / messages / processes"),
    ("us_per_cycle", "us/cycle"),
    ("best_us_per_cycle", "best us/cycle"),
    ("p99_us", "p99 us"),
    ("cpu_us_per_cycle", "CPU us/cycle (this process)"),
    ("ratio", "x events+objects"),
    ("runs", "runs"),
]


class SimLike(Node):
    """Publishes joint_states and answers every velocity command with the next one."""

    def __init__(self, messages: str, context: rclpy.Context) -> None:
        super().__init__("sim_like", context=context)
        self.raw = messages == "codecs"
        self.steps = 0
        self.last_command = time.monotonic()
        self.stamps: list[int] = []
        self.position = np.linspace(0.1, 0.6, len(JOINTS))
        self.publisher = self.create_publisher(JointState, "joint_states", 10)
        self.subscription = self.create_subscription(
            Float64MultiArray, "velocity_commands", self.on_command, 10, raw=self.raw
        )
        if self.raw:
            self.encoder = JointStateEncoder(JOINTS)
        else:
            self.message = JointState(name=JOINTS)

    def publish_state(self) -> None:
        stamp_ns = self.steps * DT_NS
        if self.raw:
            state = self.position
            self.publisher.publish(self.encoder.encode(Stamp.from_ns(stamp_ns), state, state, state))
        else:
            message = self.message
            message.position = self.position.tolist()
            message.velocity = self.position.tolist()
            message.effort = self.position.tolist()
            message.header.stamp.sec, message.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
            self.publisher.publish(message)

    def on_command(self, message: Any) -> None:
        command = decode_float64_multi_array(message).data if self.raw else np.asarray(message.data)
        if command.shape != self.position.shape:
            raise ValueError(f"a command of {command.shape[0]} values")
        self.steps += 1
        self.stamps.append(time.perf_counter_ns())
        self.last_command = time.monotonic()
        self.publish_state()


class Responder(Node):
    """Answers every joint_states with a zero velocity command."""

    def __init__(self, messages: str, context: rclpy.Context) -> None:
        super().__init__("responder", context=context)
        self.raw = messages == "codecs"
        self.publisher = self.create_publisher(Float64MultiArray, "velocity_commands", 10)
        self.subscription = self.create_subscription(JointState, "joint_states", self.on_state, 10, raw=self.raw)
        self.zero = np.zeros(len(JOINTS))
        self.decoder = JointStateDecoder()
        self.encoder = Float64MultiArrayEncoder()

    def on_state(self, message: Any) -> None:
        if self.raw:
            position = self.decoder.decode(message).position
            self.publisher.publish(self.encoder.encode(self.zero * position))
        else:
            position = np.asarray(message.position)
            self.publisher.publish(Float64MultiArray(data=(self.zero * position).tolist()))


class WaitSetLoop:
    """One wait set on the nodes' subscriptions: wait, take what is ready, call its callback.

    What an executor does per turn, without the rest (timers, services, guard conditions,
    tasks, per-turn handle bookkeeping): the loop for nodes whose hot path is subscriptions.
    """

    def __init__(self, context: rclpy.Context, nodes: list[Node]) -> None:
        self.context = context
        self.subscriptions: list[Subscription] = [s for node in nodes for s in node.subscriptions]
        self.wait_set = _rclpy.WaitSet(len(self.subscriptions), 0, 0, 0, 0, 0, context.handle)
        self._entries = [(s.handle, s.handle.pointer, s.msg_type, s.raw, s.callback) for s in self.subscriptions]

    def spin_once(self, timeout_sec: float) -> None:
        wait_set = self.wait_set
        wait_set.clear_entities()
        for handle, *_ in self._entries:
            wait_set.add_subscription(handle)
        wait_set.wait(int(timeout_sec * 1e9))
        ready = wait_set.get_ready_entities("subscription")
        for handle, pointer, message_type, raw, callback in self._entries:
            if pointer in ready:
                taken = handle.take_message(message_type, raw)
                if taken is not None:
                    callback(taken[0])

    def remove_node(self, node: Node) -> None:
        """Stop waiting on the node's subscriptions (before it is destroyed)."""
        self.wait_set.clear_entities()
        self._entries = [entry for entry in self._entries if entry[0] not in {s.handle for s in node.subscriptions}]

    def shutdown(self) -> None:
        self.wait_set.clear_entities()
        self.wait_set.destroy_when_not_in_use()


def make_loop(kind: str, context: rclpy.Context, nodes: list[Node]) -> Any:
    """A loop with `spin_once(timeout_sec)` over these nodes."""
    if kind == "waitset":
        return WaitSetLoop(context, nodes)
    executors = {"events": EventsExecutor, "wait_set_executor": WaitSetExecutor, "single": SingleThreadedExecutor}
    executor = executors[kind](context=context)
    for node in nodes:
        executor.add_node(node)
    return executor


class Pair:
    """The sim-like node here, the responder here or in a child process. Use as a context manager."""

    def __init__(self, loop: str, messages: str, processes: int) -> None:
        self.loop_kind, self.messages, self.processes = loop, messages, processes
        self.context = rclpy.Context()
        self.child: subprocess.Popen | None = None

    def __enter__(self) -> Pair:
        rclpy.init(context=self.context)
        self.sim = SimLike(self.messages, self.context)
        self.nodes: list[Node] = [self.sim]
        if self.processes == 1:
            self.nodes.append(Responder(self.messages, self.context))
        else:
            self.child = subprocess.Popen(
                [sys.executable, str(Path(__file__)), "--responder", self.loop_kind, self.messages],
                stdin=subprocess.DEVNULL,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.PIPE,
                env=dict(os.environ),
            )
        self.loop = make_loop(self.loop_kind, self.context, self.nodes)
        return self

    def __exit__(self, *exc: object) -> None:
        if self.child is not None:
            self.child.terminate()
            try:
                self.child.wait(timeout=5.0)
            except subprocess.TimeoutExpired:
                self.child.kill()
                self.child.wait()
        for node in self.nodes:  # out of the loop before destroyed: destroying a node in use crashed
            self.loop.remove_node(node)
            node.destroy_node()
        self.loop.shutdown()
        rclpy.shutdown(context=self.context)

    def _spin_until(self, steps: int, timeout: float, resend: bool) -> None:
        sim, loop = self.sim, self.loop
        deadline = time.monotonic() + timeout
        while sim.steps < steps:
            loop.spin_once(SPIN_TIMEOUT)
            now = time.monotonic()
            if resend and now - sim.last_command > RESEND_AFTER:
                sim.last_command = now
                sim.publish_state()
            if now > deadline:
                child = self.child.stderr.read().decode() if self.child and self.child.poll() is not None else ""
                raise RuntimeError(f"{self.label()}: {sim.steps} of {steps} cycles in {timeout} s {child}".strip())

    def label(self) -> str:
        return f"{self.loop_kind} / {self.messages} / {self.processes} process{'es' if self.processes > 1 else ''}"

    def run(self) -> dict[str, float]:
        """Warm up, then time CYCLES cycles."""
        self._spin_until(WARMUP, STARTUP_TIMEOUT, resend=True)
        self.sim.stamps.clear()
        goal = self.sim.steps + CYCLES
        cpu, wall = time.process_time(), time.perf_counter()
        self._spin_until(goal, RUN_TIMEOUT, resend=False)
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        intervals = np.diff(np.array(self.sim.stamps, dtype=np.int64)) / 1e3
        return {
            "wall_s": wall,
            "cpu_us_per_cycle": cpu / CYCLES * 1e6,
            "p99_us": float(np.percentile(intervals, 99)),
        }


def responder_main(loop: str, messages: str) -> int:
    """The child process: a responder spun by `loop` until SIGTERM."""
    context = rclpy.Context()
    rclpy.init(context=context)
    node = Responder(messages, context)
    spinner = make_loop(loop, context, [node])
    try:
        while context.ok():
            spinner.spin_once(SPIN_TIMEOUT)
    except KeyboardInterrupt:
        pass
    finally:
        spinner.remove_node(node)
        node.destroy_node()
        spinner.shutdown()
        rclpy.try_shutdown(context=context)
    return 0


def _summary(loop: str, messages: str, processes: int, runs: list[dict[str, float]]) -> dict[str, Any]:
    wall = statistics.median(run["wall_s"] for run in runs)
    return {
        "label": f"{loop} / {messages} / {processes} process{'es' if processes > 1 else ''}",
        "loop": loop,
        "messages": messages,
        "processes": processes,
        "us_per_cycle": wall / CYCLES * 1e6,
        "best_us_per_cycle": min(run["wall_s"] for run in runs) / CYCLES * 1e6,
        "p99_us": statistics.median(run["p99_us"] for run in runs),
        "cpu_us_per_cycle": statistics.median(run["cpu_us_per_cycle"] for run in runs),
        "runs": len(runs),
        "walls_s": [run["wall_s"] for run in runs],
    }


def run() -> dict[str, Any]:
    import gc

    runs: dict[tuple[str, str, int], list[dict[str, float]]] = {}
    cases = [(loop, messages, processes) for processes in (1, 2) for loop, messages in CASES]
    for _ in range(REPETITIONS):  # interleaved: a slow spell of the machine hits every case alike
        for case in cases:
            with Pair(*case) as pair:
                gc.collect()
                gc.freeze()
                try:
                    runs.setdefault(case, []).append(pair.run())
                finally:
                    gc.unfreeze()
    rows = [_summary(*case, runs[case]) for case in cases]
    for row in rows:
        baseline = next(
            r for r in rows if (r["loop"], r["messages"], r["processes"]) == ("events", "objects", row["processes"])
        )
        row["ratio"] = row["us_per_cycle"] / baseline["us_per_cycle"]
    return {
        "name": "executor_loops",
        "title": f"main loops: a sim-like pair turning around, {CYCLES} cycles, median of {REPETITIONS} runs",
        "columns": COLUMNS,
        "rows": rows,
        "notes": [
            "cycle = joint_states out, velocity_commands back (no physics); events: EventsExecutor.spin_once; "
            "waitset: one _rclpy.WaitSet on the hot subscriptions, take_message, callback; wait_set_executor: "
            "WaitSetExecutor (a full Executor on that loop); single: "
            "SingleThreadedExecutor; objects: rclpy messages; codecs: raw subscriptions + ros_adapters.codecs.",
            "2 processes: the responder in a child process with the same loop and messages; CPU is this "
            "process's (the sim side) only. gc on, start-up objects frozen.",
        ],
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--responder", nargs=2, metavar=("LOOP", "MESSAGES"), help="run the child's responder")
    arguments = parser.parse_args(argv)
    if arguments.responder:
        return responder_main(*arguments.responder)
    from benchmarks.report import render  # the package isolates ROS; the child inherits the parent's domain

    print(render(run()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
