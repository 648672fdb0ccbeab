"""Example 2 through the in-process node graph in lockstep, against the transport floor.

One process, one rclpy Context and one executor spun from the main thread. Graphs:
- full: robot_sim (lockstep, limits off) + kinematic_controller + circle_publisher, the
  parameters of EXAMPLES['example2_linear'] (controller and publisher on sim time), one
  reference sample per message (points_per_message 1, the default);
- full, 10 / 20 points: the same with points_per_message 10 / 20, one reference message
  every 10 / 20 ticks (the same run to the bit, test/test_graph_lockstep.py);
- sim + controller: the same without the reference stream; the controller follows a
  constant target_pose (the circle's start), so the difference to `full` is the cost of
  the circle_publisher node and of the reference messages;
- floor: robot_sim + a trivial responder that answers every joint_states with a zero
  Float64MultiArray on velocity_commands: rclpy + DDS + robot_sim, nothing of the
  controller or the publisher.

Each run builds a fresh graph, spins until the sim has made WARMUP_STEPS steps (discovery
and start-up), freezes the start-up objects out of the collector (as run_node does) and
then times STEPS steps (1200 = 12 s of sim time at dt = 0.01 s). Two ways to spin:
- spin_once: `while steps < goal: executor.spin_once(timeout_sec=0.05)`;
- future: `executor.spin_until_future_complete(future, timeout_sec=...)`, the future
  completed from the sim's command callback when the step count is reached;
- wait_set: the spin_once loop on ros_adapters.wait_set_executor.WaitSetExecutor instead of
  the EventsExecutor.

Where the time goes, reported apart from the timing runs:
- `message_costs()`: build, serialize, deserialize and parse of each message of a step,
  outside the graph;
- `breakdown()`: one full-graph run with every callback, publish and core call timed
  (per-call perf_counter_ns; what no callback covers is the executor and the transport);
- `profile()`: one full-graph run under cProfile (self time per component; indicative, the
  profiler inflates Python calls several times).

Run alone: python -m benchmarks.lockstep_graph
"""

from __future__ import annotations

import cProfile
import gc
import pstats
import statistics
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import rclpy
from geometry_msgs.msg import PoseStamped
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.task import Future
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

import benchmarks  # noqa: F401 - isolates ROS before rclpy is initialized
from benchmarks.report import median_call_us, render, table, target
from control_core.references.trajectories import Circle, rotation_with_z_along
from control_core.simulation.simulator import Interface
from graph_tools.examples import EXAMPLES, Example
from kinematic_controller.node import KinematicControllerNode
from robot_sim.node import RobotSimNode
from ros_adapters.messages import pose_stamped
from ros_adapters.wait_set_executor import WaitSetExecutor
from task_publishers.circle import CirclePublisherNode

EXAMPLE = EXAMPLES["example2_linear"]
STEPS = EXAMPLE.cycles  # 1200 steps of 0.01 s = 12 s of sim time
WARMUP_STEPS = 20
REPETITIONS = 5
STARTUP_TIMEOUT = 30.0
RUN_TIMEOUT = 60.0
SPIN_ONCE_TIMEOUT = 0.05
#: Issue 10: the full graph >= 100x real time, and within 1.6x of the floor measured in the same run.
TARGET_RTF = 100.0
TARGET_FLOOR_RATIO = 1.6
LOOPS = ("spin_once", "future")
#: The graphs also timed on the WaitSetExecutor (loop "wait_set"), beside spin_once.
WAIT_SET_KINDS = ("full", "floor")
#: The full graph's kinds and their circle_publisher points_per_message.
FULL = {"full": 1, "full10": 10, "full20": 20}

COLUMNS = [
    ("label", "graph / executor loop"),
    ("us_per_step", "us/step"),
    ("best_us_per_step", "best us/step"),
    ("wall_s", "wall s"),
    ("rtf", "RTF x"),
    ("step_median_us", "step med us"),
    ("step_p99_us", "step p99 us"),
    ("cpu_us_per_step", "CPU us/step"),
    ("startup_s", "start-up s"),
    ("runs", "runs"),
]


class TimedSim(RobotSimNode):
    """robot_sim that stamps each lockstep step and completes a future at a step count."""

    def __init__(self, **kwargs: Any) -> None:
        self.goal: int | None = None
        self.done: Future | None = None
        self.stamps: np.ndarray | None = None
        self.first = 0
        super().__init__(**kwargs)

    def arm(self, steps: int) -> Future:
        """Record the next `steps` steps; the returned future completes at the last one."""
        self.first = self.sim.steps
        self.goal = self.first + steps
        self.stamps = np.zeros(steps + 1, dtype=np.int64)
        self.stamps[0] = time.perf_counter_ns()
        self.done = Future()
        return self.done

    def accepted(self, interface_before: Interface, holding_before: bool) -> None:
        super().accepted(interface_before, holding_before)  # lockstep: one step per accepted command
        if self.goal is not None:
            index = self.sim.steps - self.first
            if 0 < index < self.stamps.size:
                self.stamps[index] = time.perf_counter_ns()
            if self.sim.steps >= self.goal and not self.done.done():
                self.done.set_result(self.sim.steps)


class ZeroResponder(Node):
    """Answers every joint_states with a zero velocity command: no controller at all."""

    def __init__(self, joints: int, **kwargs: Any) -> None:
        super().__init__("zero_responder", **kwargs)
        self.zero = [0.0] * joints
        self.publisher = self.create_publisher(Float64MultiArray, "velocity_commands", 10)
        self.create_subscription(JointState, "joint_states", self.on_joint_states, 10)

    def on_joint_states(self, message: JointState) -> None:
        self.publisher.publish(Float64MultiArray(data=self.zero))


class TargetPoseSender(Node):
    """Publishes one constant target_pose as soon as the controller subscribes."""

    def __init__(self, message: PoseStamped, **kwargs: Any) -> None:
        super().__init__("target_pose_sender", **kwargs)
        self.message = message
        self.publisher = self.create_publisher(PoseStamped, "target_pose", 10)
        self.timer = self.create_timer(0.01, self.send_when_matched, clock=rclpy.clock.Clock())

    def send_when_matched(self) -> None:
        if self.publisher.get_subscription_count() > 0:
            self.publisher.publish(self.message)
            self.timer.cancel()


def _parameters(values: dict[str, Any]) -> list[Parameter]:
    return [Parameter(name, value=value) for name, value in values.items()]


def example_circle(example: Example) -> Circle:
    """The circle the example's circle_publisher streams, from its parameters."""
    values = example.publisher_parameters
    return Circle(
        values["radius"],
        values["center"],
        values["angular_speed"],
        values["plane"],
        rotation_with_z_along(np.asarray(values["fixed_axis"], dtype=float)),
    )


def circle_start_target(example: Example) -> PoseStamped:
    return pose_stamped(example_circle(example).sample(0.0), 0, "")


class LockstepGraph:
    """One graph in a fresh Context with its own EventsExecutor. Use as a context manager."""

    def __init__(self, kind: str, example: Example = EXAMPLE, executor: type = EventsExecutor) -> None:
        self.kind = kind
        self.example = example
        self.executor_type = executor
        self.context = rclpy.Context()
        self.nodes: list[Node] = []

    def _add(self, factory: Callable[..., Node], **values: Any) -> Node:
        node = factory(context=self.context, parameter_overrides=_parameters(values))
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def __enter__(self) -> LockstepGraph:
        self.started = time.monotonic()
        rclpy.init(context=self.context, args=["--ros-args", "--log-level", "error"])
        self.executor = self.executor_type(context=self.context)
        try:
            self._build()
        except BaseException:
            self.__exit__()
            raise
        return self

    def _build(self) -> None:
        example = self.example
        self.sim: TimedSim = self._add(TimedSim, mode="lockstep", enforce_joint_limits=False, **example.sim)
        if self.kind == "floor":
            self._add(lambda **kwargs: ZeroResponder(self.sim.robot.nq, **kwargs))
        else:
            self._add(KinematicControllerNode, use_sim_time=True, **example.controller)
            if self.kind in FULL:
                self._add(
                    CirclePublisherNode,
                    use_sim_time=True,
                    points_per_message=FULL[self.kind],
                    **example.publisher_parameters,
                )
            else:
                message = circle_start_target(example)
                self._add(lambda **kwargs: TargetPoseSender(message, **kwargs))

    def __exit__(self, *exc: object) -> None:
        self.executor.shutdown()
        for node in self.nodes:
            node.destroy_node()
        rclpy.shutdown(context=self.context)

    def start(self) -> float:
        """Spin until the sim steps; the start-up time [s] from building the graph."""
        deadline = time.monotonic() + STARTUP_TIMEOUT
        while self.sim.sim.steps < WARMUP_STEPS:
            if time.monotonic() > deadline:
                raise RuntimeError(f"{self.kind} graph: no {WARMUP_STEPS} lockstep steps in {STARTUP_TIMEOUT} s")
            self.executor.spin_once(timeout_sec=SPIN_ONCE_TIMEOUT)
        return time.monotonic() - self.started

    def run(self, steps: int, loop: str) -> float:
        """Spin `steps` lockstep steps with `loop`; the wall time [s]."""
        done = self.sim.arm(steps)
        goal = self.sim.goal
        start = time.perf_counter()
        if loop in ("spin_once", "wait_set"):
            executor, sim = self.executor, self.sim.sim
            while sim.steps < goal:
                executor.spin_once(timeout_sec=SPIN_ONCE_TIMEOUT)
                if time.perf_counter() - start > RUN_TIMEOUT:
                    break
        else:
            self.executor.spin_until_future_complete(done, timeout_sec=RUN_TIMEOUT)
        wall = time.perf_counter() - start
        if not done.done():
            raise RuntimeError(
                f"{self.kind} graph, {loop}: {self.sim.sim.steps - self.sim.first} of {steps} steps in {wall:.1f} s"
            )
        return wall


def one_run(kind: str, loop: str) -> dict[str, Any]:
    with LockstepGraph(kind, executor=WaitSetExecutor if loop == "wait_set" else EventsExecutor) as graph:
        startup = graph.start()
        gc.collect()
        gc.freeze()
        try:
            cpu = time.process_time()
            wall = graph.run(STEPS, loop)
            cpu = time.process_time() - cpu
        finally:
            gc.unfreeze()
        intervals = np.diff(graph.sim.stamps) / 1e3
    return {
        "wall_s": wall,
        "cpu_s": cpu,
        "startup_s": startup,
        "step_median_us": float(np.median(intervals)),
        "step_p99_us": float(np.percentile(intervals, 99)),
    }


LABELS = {
    "full": "full: sim + controller + circle_publisher",
    "full10": "full, points_per_message 10",
    "full20": "full, points_per_message 20",
    "controller": "sim + controller (constant target_pose)",
    "floor": "floor: sim + zero responder",
}


def summarize(kind: str, loop: str, runs: list[dict[str, Any]]) -> dict[str, Any]:
    wall = statistics.median(run["wall_s"] for run in runs)
    dt = EXAMPLE.sim["dt"]
    return {
        "label": f"{LABELS[kind]} [{loop}]",
        "kind": kind,
        "loop": loop,
        "wall_s": wall,
        "us_per_step": wall / STEPS * 1e6,
        "best_us_per_step": min(run["wall_s"] for run in runs) / STEPS * 1e6,
        "rtf": STEPS * dt / wall,
        "step_median_us": statistics.median(run["step_median_us"] for run in runs),
        "step_p99_us": statistics.median(run["step_p99_us"] for run in runs),
        "cpu_us_per_step": statistics.median(run["cpu_s"] for run in runs) / STEPS * 1e6,
        "startup_s": statistics.median(run["startup_s"] for run in runs),
        "runs": len(runs),
        "walls_s": [run["wall_s"] for run in runs],
    }


class Stopwatch:
    """Per-call times [ns] of wrapped callables, by label."""

    def __init__(self) -> None:
        self.samples: dict[str, list[int]] = {}

    def wrap(self, label: str, function: Callable[..., Any]) -> Callable[..., Any]:
        samples = self.samples.setdefault(label, [])
        clock = time.perf_counter_ns

        def timed(*arguments: Any) -> Any:
            start = clock()
            try:
                return function(*arguments)
            finally:
                samples.append(clock() - start)

        return timed

    def wrap_message_callback(self, label: str, function: Callable[[Any], Any]) -> Callable[[Any], Any]:
        timed = self.wrap(label, function)

        def callback(message: Any) -> Any:  # one parameter: rclpy inspects the signature
            return timed(message)

        return callback


def _name(function: Callable[..., Any]) -> str:
    return getattr(function, "__qualname__", type(function).__name__)


def instrument(graph: LockstepGraph, stopwatch: Stopwatch) -> None:
    """Time every subscription and timer callback, every publish, and the nodes' core calls."""
    for node in graph.nodes:
        name = node.get_name()
        for subscription in node.subscriptions:
            subscription.callback = stopwatch.wrap_message_callback(
                f"{name}: {_name(subscription.callback)} ({subscription.topic_name})", subscription.callback
            )
        for timer in node.timers:
            timer.callback = stopwatch.wrap(f"{name}: timers (diagnostics, resend)", timer.callback)
        for publisher in node.publishers:
            publisher.publish = stopwatch.wrap(
                f"{name}:   in callbacks: publish {publisher.topic_name}", publisher.publish
            )
        if isinstance(node, KinematicControllerNode):
            node.kinematics.update = stopwatch.wrap(
                f"{name}:   in callbacks: Kinematics.update", node.kinematics.update
            )
            node.law.compute = stopwatch.wrap(f"{name}:   in callbacks: KinematicControlLaw.compute", node.law.compute)
        if isinstance(node, CirclePublisherNode):
            node.trajectory.sample = stopwatch.wrap(f"{name}:   in callbacks: Circle.sample", node.trajectory.sample)


BREAKDOWN_COLUMNS = [
    ("label", "where (instrumented run, per-call perf_counter_ns)"),
    ("calls_per_step", "calls/step"),
    ("median_us", "median us/call"),
    ("us_per_step", "us/step"),
    ("share_percent", "% of wall"),
]


def breakdown(kind: str = "full", steps: int = STEPS) -> dict[str, Any]:
    """One run with every callback, publish and core call timed: where a lockstep step goes.

    Callback times include the publishes they make; what no callback covers is the executor
    and transport: taking and deserializing each message into its Python object, dispatch,
    waiting, and the spin loop.
    """
    stopwatch = Stopwatch()
    with LockstepGraph(kind) as graph:
        graph.start()
        instrument(graph, stopwatch)
        for samples in stopwatch.samples.values():
            samples.clear()
        gc.collect()
        gc.freeze()
        try:
            wall = graph.run(steps, "spin_once")
        finally:
            gc.unfreeze()
    wall_ns = wall * 1e9
    rows = []
    in_callbacks = 0.0
    for label, samples in stopwatch.samples.items():
        values = np.array(samples, dtype=float)
        total = float(values.sum())
        if "in callbacks:" not in label:
            in_callbacks += total
        if total / steps < 500.0:  # under 0.5 us a step: diagnostics and other timers
            continue
        rows.append(
            {
                "label": label,
                "calls_per_step": values.size / steps,
                "median_us": float(np.median(values)) / 1e3,
                "us_per_step": total / steps / 1e3,
                "share_percent": 100.0 * total / wall_ns,
            }
        )
    outside = wall_ns - in_callbacks
    rows.append(
        {
            "label": "executor + transport outside callbacks (take, deserialize to Python, dispatch)",
            "us_per_step": outside / steps / 1e3,
            "share_percent": 100.0 * outside / wall_ns,
        }
    )
    rows.append({"label": "wall (instrumented)", "us_per_step": wall_ns / steps / 1e3, "share_percent": 100.0})
    return {"kind": kind, "wall_s": wall, "rows": rows}


MESSAGE_COLUMNS = [
    ("label", "message (per step: sent / taken)"),
    ("per_step", "sent/taken"),
    ("build_us", "build us"),
    ("serialize_us", "serialize us"),
    ("deserialize_us", "deserialize us"),
    ("parse_us", "our parse us"),
    ("bytes", "bytes"),
]


def message_costs(example: Example = EXAMPLE) -> list[dict[str, Any]]:
    """Python-side cost of each message a full-graph step sends, outside the graph.

    build: the package's own construction (as the nodes do); serialize / deserialize:
    rclpy.serialization, the same typesupport conversions publish and take run; parse: the
    package's conversion of the received message (JointOrder, reference_samples).
    """
    from rclpy.serialization import deserialize_message, serialize_message
    from rosgraph_msgs.msg import Clock
    from trajectory_msgs.msg import MultiDOFJointTrajectory

    from control_core.model.robot_model import RobotModel
    from ros_adapters.joint_order import JointOrder
    from ros_adapters.messages import (
        float_array,
        reference_message,
        reference_points_message,
        reference_samples,
        time_msg,
    )

    robot = RobotModel.shipped(example.sim["robot"])
    q = robot.initial_positions + 0.1
    circle = example_circle(example)
    sample = circle.sample(1.23)
    stamp = 1_230_000_000
    joint_order = JointOrder(robot.joint_names)

    def joint_state() -> JointState:
        message = JointState(name=robot.joint_names, position=q.tolist(), velocity=q.tolist())
        message.header.stamp = time_msg(stamp)
        return message

    cases = [
        ("sensor_msgs/JointState (sim -> controller)", 1, joint_state, JointState, lambda m: joint_order.positions(m)),
        ("rosgraph_msgs/Clock (sim -> 3 subscriptions)", 3, lambda: Clock(clock=time_msg(stamp)), Clock, None),
        (
            "trajectory_msgs/MultiDOFJointTrajectory (reference)",
            1,
            lambda: reference_message(sample, stamp, "base_link", ""),
            MultiDOFJointTrajectory,
            reference_samples,
        ),
        (
            "MultiDOFJointTrajectory, 10 points (points_per_message 10)",
            0.1,
            lambda: reference_points_message(
                [(k * 10_000_000, circle.sample(1.23 + k * 0.01)) for k in range(10)], stamp, "base_link", ""
            ),
            MultiDOFJointTrajectory,
            reference_samples,
        ),
        ("std_msgs/Float64MultiArray (velocity_commands)", 1, lambda: float_array(q), Float64MultiArray, None),
        (
            "std_msgs/Float64MultiArray (task_error, labelled; no subscriber)",
            1,
            lambda: float_array(q[:4], "position_x,position_y,position_z,axis_z"),
            Float64MultiArray,
            None,
        ),
    ]
    rows = []
    for label, per_step, build, message_type, parse in cases:
        message = build()
        data = serialize_message(message)
        received = deserialize_message(data, message_type)
        rows.append(
            {
                "label": label,
                "per_step": per_step,
                "build_us": median_call_us(build),
                "serialize_us": median_call_us(lambda m=message: serialize_message(m)),
                "deserialize_us": median_call_us(lambda d=data, t=message_type: deserialize_message(d, t)),
                "parse_us": median_call_us(lambda p=parse, m=received: p(m)) if parse else "",
                "bytes": len(data),
            }
        )
    rows.append(
        {
            "label": "Circle.sample (circle_publisher, per /clock)",
            "per_step": 1,
            "build_us": median_call_us(lambda: circle.sample(1.23)),
        }
    )
    return rows


def _category(key: tuple[str, int, str]) -> str:
    filename, _, name = key
    for package in ("kinematic_controller", "kinematic_control", "robot_sim", "task_publishers"):
        if f"/{package}/" in filename:
            return f"ours: {package}"
    if "/msg/_" in filename:
        return "ROS message classes (Python __init__/setters)"
    if "/rclpy/" in filename:
        return "rclpy Python layer"
    if "/numpy/" in filename:
        return "numpy Python layer"
    if filename == "~":
        if "spin_once" in name or "spin_until_future_complete" in name:
            return "EventsExecutor C++ (wait, take, deserialize, dispatch)"
        if "_rclpy_pybind11" in name:
            return "rclpy C extension (publish: serialize + DDS write; clock)"
        if "pinocchio" in name:
            return "pinocchio"
        if "numpy" in name:
            return "numpy C functions"
        return "other built-ins"
    return "other Python"


PROFILE_COLUMNS = [
    ("label", "where (cProfile, one full-graph run)"),
    ("calls_per_step", "calls/step"),
    ("us_per_step", "us/step"),
    ("share_percent", "% of profiled"),
]


def profile(steps: int = STEPS) -> dict[str, Any]:
    """The full graph once under cProfile: self time by component, and the top functions."""
    with LockstepGraph("full") as graph:
        graph.start()
        gc.collect()
        gc.freeze()
        profiler = cProfile.Profile()
        profiler.enable()
        try:
            wall = graph.run(steps, "spin_once")
        finally:
            profiler.disable()
            gc.unfreeze()
    stats = pstats.Stats(profiler).stats  # {key: (primitive calls, calls, tottime, cumtime, callers)}
    total = sum(entry[2] for entry in stats.values())
    categories: dict[str, list[float]] = {}
    for key, entry in stats.items():
        category = categories.setdefault(_category(key), [0.0, 0.0])
        category[0] += entry[1]
        category[1] += entry[2]
    components = [
        {
            "label": name,
            "calls_per_step": calls / steps,
            "us_per_step": seconds / steps * 1e6,
            "share_percent": 100.0 * seconds / total,
        }
        for name, (calls, seconds) in sorted(categories.items(), key=lambda item: -item[1][1])
    ]
    top = sorted(stats.items(), key=lambda item: -item[1][2])[:12]
    functions = [
        {
            "label": name if filename == "~" else f"{name} ({'/'.join(filename.rsplit('/', 2)[-2:])}:{line})",
            "calls_per_step": entry[1] / steps,
            "us_per_step": entry[2] / steps * 1e6,
            "share_percent": 100.0 * entry[2] / total,
        }
        for (filename, line, name), entry in top
    ]
    return {"wall_s": wall, "us_per_step": wall / steps * 1e6, "components": components, "top_functions": functions}


def run(details: bool = True) -> dict[str, Any]:
    cases = [(kind, loop) for kind in (*FULL, "controller", "floor") for loop in LOOPS]
    cases += [(kind, "wait_set") for kind in WAIT_SET_KINDS]
    runs: dict[tuple[str, str], list[dict[str, Any]]] = {case: [] for case in cases}
    for _ in range(REPETITIONS):  # interleaved, so a slow spell of the machine hits every case alike
        for case in cases:
            runs[case].append(one_run(*case))
    rows = [summarize(kind, loop, runs[kind, loop]) for kind, loop in cases]
    by = {(row["kind"], row["loop"]): row for row in rows}
    targets = [
        target(
            f"full graph real-time factor, points_per_message {points} [{loop}]",
            by[kind, loop]["rtf"],
            TARGET_RTF,
            "x",
            at_most=False,
        )
        for kind, points in FULL.items()
        for loop in LOOPS
    ]
    targets += [
        target(
            f"full graph us/step against the floor, points_per_message {points} [{loop}]",
            by[kind, loop]["us_per_step"] / by["floor", loop]["us_per_step"],
            TARGET_FLOOR_RATIO,
            "x",
            at_most=True,
        )
        for kind, points in FULL.items()
        for loop in LOOPS
    ]
    notes = []
    for loop in LOOPS:
        full, controller, floor = (by[kind, loop]["us_per_step"] for kind in ("full", "controller", "floor"))
        notes.append(
            f"[{loop}] per step: floor (rclpy/DDS + robot_sim) {floor:.0f} us = {100 * floor / full:.0f} %; "
            f"controller node {controller - floor:.0f} us = {100 * (controller - floor) / full:.0f} %; "
            f"reference stream (circle_publisher + reference messages) {full - controller:.0f} us "
            f"= {100 * (full - controller) / full:.0f} %"
        )
        for kind, points in FULL.items():
            if points > 1:
                batched = by[kind, loop]["us_per_step"]
                notes.append(
                    f"[{loop}] points_per_message {points}: {batched:.0f} us/step, the reference stream "
                    f"{batched - controller:.0f} us (1 point: {full - controller:.0f} us)"
                )
    for kind in WAIT_SET_KINDS:
        events, wait_set = by[kind, "spin_once"], by[kind, "wait_set"]
        notes.append(
            f"[wait_set] {kind}: WaitSetExecutor {wait_set['cpu_us_per_step']:.0f} CPU us/step against "
            f"EventsExecutor {events['cpu_us_per_step']:.0f} ({wait_set['us_per_step']:.0f} / "
            f"{events['us_per_step']:.0f} wall us/step)"
        )
    notes.append(
        f"Example 2 ({EXAMPLE.name}), {STEPS} timed steps after {WARMUP_STEPS} start-up steps, "
        f"median of {REPETITIONS} fresh graphs (cases interleaved); RTF = {STEPS} x dt / wall (median); "
        "best: the fastest run; 'step' columns: step-to-step wall intervals; CPU: this process's CPU time "
        "per step (median; steadier than wall time on a busy machine); "
        "gc on, start-up objects frozen (as run_node does)."
    )
    section: dict[str, Any] = {
        "name": "lockstep_graph",
        "title": "lockstep graph: Example 2, 1200 steps, one process, one executor (WaitSetExecutor in [wait_set])",
        "columns": COLUMNS,
        "rows": rows,
        "targets": targets,
        "notes": notes,
    }
    if details:
        section["messages"] = message_costs()
        section["breakdown"] = breakdown()
        section["profile"] = profile()
    return section


def render_details(section: dict[str, Any]) -> str:
    parts = []
    if "messages" in section:
        parts += [
            "== lockstep messages: Python-side cost of each message of a step, measured outside the graph "
            "(median of 2000) ==",
            table(section["messages"], MESSAGE_COLUMNS),
        ]
    if "breakdown" in section:
        result = section["breakdown"]
        parts += [
            f"== lockstep breakdown: one instrumented full-graph run, {result['wall_s']:.3f} s wall ==",
            table(result["rows"], BREAKDOWN_COLUMNS),
        ]
    if "profile" in section:
        result = section["profile"]
        parts += [
            f"== lockstep cProfile: one full-graph run ({result['us_per_step']:.0f} us/step under the profiler; "
            "self times, indicative only: the profiler inflates Python calls) ==",
            table(result["components"], PROFILE_COLUMNS),
            "top functions by self time:",
            table(result["top_functions"], PROFILE_COLUMNS),
        ]
    return "\n".join(parts)


def main() -> int:
    section = run()
    print(render(section))
    print()
    print(render_details(section))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
