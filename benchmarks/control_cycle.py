"""The KR5 full-pose control cycle, ours against UAIBot's (the notes' Example 1 cycle).

One cycle is what the controller node does per joint_states: `Kinematics.update(q)` (forward
kinematics and joint Jacobians) then `KinematicControlLaw.compute` (the pose task's r and
J_r, F(r) - dr/dt, the damped solve). Each cycle is timed alone with perf_counter_ns at a
different random q within the joint limits, after a warm-up, with the garbage collector off.
The split times each part alone at the same configurations. A tight loop keeps the
cycle's code and data in the caches; the "interleaved" row runs a reference message round
trip (serialize, deserialize, parse; untimed) between cycles, as a node does other work.

UAIBot runs the notes' own cycle: `jac_geo(q)`, r and J_r built with np.matrix, and
`dp_inv(J_r, 0.001) * F(r)`, in its default mode (C++ kinematics, float32) and in
mode='python' (float64), on the same configurations and the same target pose.

Run alone: python -m benchmarks.control_cycle
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from rclpy.serialization import deserialize_message, serialize_message
from trajectory_msgs.msg import MultiDOFJointTrajectory

import benchmarks  # noqa: F401 - isolates ROS before anything starts it
from benchmarks.report import collector_off, render, statistics_us, target
from control_core.control.control_functions import LinearControl
from control_core.control.control_law import KinematicControlLaw, damped_pinv_solve
from control_core.model.robot_model import Kinematics, RobotModel
from control_core.references.pose_reference import PoseReference
from control_core.references.trajectories import Circle
from control_core.tasks import MidpointTask, RelativePositionTask, StackedTask
from graph_tools.examples import EXAMPLES, controller_for, trajectory_for
from ros_adapters.messages import reference_message, reference_samples

CYCLES = 20_000
WARMUP = 2_000
INTERLEAVED_CYCLES = 5_000
UAIBOT_CYCLES = 500
UAIBOT_WARMUP = 50
#: Issue 10: the KR5 full-pose cycle <= 12 us and Example 3's two-arm stack <= 16 us (medians).
TARGET_US = 12.0
STACK_TARGET_US = 16.0
SEED = 20261214

COLUMNS = [
    ("label", "what (per call)"),
    ("median_us", "median us"),
    ("p90_us", "p90 us"),
    ("p99_us", "p99 us"),
    ("count", "calls"),
]


def time_calls(
    step: Callable[[Any], object], arguments: Sequence[Any], before: Callable[[Any], object] | None = None
) -> np.ndarray:
    """The time [ns] of each `step(argument)`; `before(argument)` runs untimed first."""
    times = np.empty(len(arguments), dtype=np.int64)
    clock = time.perf_counter_ns
    if before is None:
        for index, argument in enumerate(arguments):
            start = clock()
            step(argument)
            times[index] = clock() - start
    else:
        for index, argument in enumerate(arguments):
            before(argument)
            start = clock()
            step(argument)
            times[index] = clock() - start
    return times


def measure(
    label: str,
    step: Callable[[Any], object],
    arguments: Sequence[Any],
    warmup: int,
    before: Callable[[Any], object] | None = None,
) -> dict[str, Any]:
    time_calls(step, arguments[:warmup], before)
    with collector_off():
        times = time_calls(step, arguments, before)
    return {"label": label, **statistics_us(times)}


def random_configurations(robot: RobotModel, count: int, seed: int = SEED) -> np.ndarray:
    """count configurations drawn uniformly within the joint limits, shape (count, n)."""
    return np.random.default_rng(seed).uniform(robot.lower, robot.upper, size=(count, robot.nq))


def example_1_setup() -> tuple[RobotModel, Any, PoseReference]:
    """The KR5, Example 1's control law (full pose, F = -2 r) and its target pose."""
    example = EXAMPLES["example1_linear"]
    robot = RobotModel.shipped(example.sim["robot"])
    reference = trajectory_for(example, robot, robot.initial_positions).sample(0.0)
    return robot, controller_for(example, robot, robot.initial_positions).law, reference


def ours(configurations: np.ndarray) -> list[dict[str, Any]]:
    robot, law, reference = example_1_setup()
    kinematics = Kinematics(robot)
    task, control_function, damping = law.task, law.control_function, law.damping
    rows = list(configurations)

    def cycle(q: np.ndarray) -> None:
        kinematics.update(q)
        law.compute(kinematics, reference)

    evaluations = []

    def keep_evaluation(q: np.ndarray) -> None:
        kinematics.update(q)
        evaluations.append(task.evaluate(kinematics, reference))

    for q in rows:
        keep_evaluation(q)
    rates = [control_function(e.value) - e.feedforward for e in evaluations]
    solve_arguments = list(zip((e.jacobian for e in evaluations), rates, strict=True))

    # As in a node, other work runs between two cycles and evicts the cycle's code and data
    # from the caches: here one round trip of the reference message (untimed).
    message = reference_message(reference, 0, robot.base_frame, "")

    def other_work(q: np.ndarray) -> None:
        reference_samples(deserialize_message(serialize_message(message), MultiDOFJointTrajectory))

    return [
        measure("ours: cycle = update + compute", cycle, rows, WARMUP),
        measure(
            "  same, interleaved with a reference message round trip",
            cycle,
            rows[:INTERLEAVED_CYCLES],
            WARMUP // 10,
            before=other_work,
        ),
        measure("  update (FK + joint Jacobians)", kinematics.update, rows, WARMUP),
        measure(
            "  compute (after update)",
            lambda _: law.compute(kinematics, reference),
            rows,
            WARMUP,
            before=kinematics.update,
        ),
        measure(
            "    task evaluate (r, J_r, dr/dt)",
            lambda _: task.evaluate(kinematics, reference),
            rows,
            WARMUP,
            before=kinematics.update,
        ),
        measure("    F(r) - dr/dt", lambda e: control_function(e.value) - e.feedforward, evaluations, WARMUP),
        measure("    damped solve", lambda a: damped_pinv_solve(a[0], a[1], damping), solve_arguments, WARMUP),
        measure("  (timer + call overhead)", lambda _: None, rows, WARMUP),
    ]


def uaibot_rows(configurations: np.ndarray) -> tuple[list[dict[str, Any]], dict[str, float]]:
    """The notes' Example 1 cycle in UAIBot, both modes; and |u_uaibot - u_ours| as a check."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        import uaibot as ub

    robot, law, reference = example_1_setup()
    htm_d = np.matrix(reference.homogeneous())
    x_d, y_d, z_d, s_d = htm_d[0:3, 0], htm_d[0:3, 1], htm_d[0:3, 2], htm_d[0:3, 3]
    arm = ub.Robot.create_kuka_kr5()
    n = len(robot.joint_names)
    columns = [np.matrix(q).reshape((n, 1)) for q in configurations]

    def notes_cycle(q: np.matrix, mode: str | None) -> np.matrix:
        jg, fk = arm.jac_geo(q) if mode is None else arm.jac_geo(q, mode=mode)
        x_e, y_e, z_e, s_e = fk[0:3, 0], fk[0:3, 1], fk[0:3, 2], fk[0:3, 3]
        r = np.matrix(np.zeros((6, 1)))
        r[0:3] = s_e - s_d
        r[3] = 1 - x_d.T * x_e
        r[4] = 1 - y_d.T * y_e
        r[5] = 1 - z_d.T * z_e
        jr = np.matrix(np.zeros((6, n)))
        jr[0:3, :] = jg[0:3, :]
        jr[3, :] = x_d.T * ub.Utils.S(x_e) * jg[3:6, :]
        jr[4, :] = y_d.T * ub.Utils.S(y_e) * jg[3:6, :]
        jr[5, :] = z_d.T * ub.Utils.S(z_e) * jg[3:6, :]
        return ub.Utils.dp_inv(jr, 0.001) * (-2.0 * r)

    kinematics = Kinematics(robot)
    agreement = {}
    for mode, name in ((None, "default"), ("python", "python")):
        deviations = []
        for q, column in zip(configurations[:50], columns[:50], strict=True):
            kinematics.update(q)
            ours_u = law.compute(kinematics, reference).command
            deviations.append(np.max(np.abs(np.asarray(notes_cycle(column, mode)).ravel() - ours_u)))
        agreement[f"max |u_uaibot_{name} - u_ours| [rad/s]"] = float(max(deviations))

    rows = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for mode, name in ((None, "default mode (C++, float32)"), ("python", "mode='python' (float64)")):
            jac_geo = (lambda q: arm.jac_geo(q)) if mode is None else (lambda q, m=mode: arm.jac_geo(q, mode=m))
            rows.append(
                measure(
                    f"uaibot {name}: jac_geo + r, J_r, dp_inv",
                    lambda q, m=mode: notes_cycle(q, m),
                    columns,
                    UAIBOT_WARMUP,
                )
            )
            rows.append(measure("  jac_geo alone", jac_geo, columns, UAIBOT_WARMUP))
    return rows, agreement


def two_arm_stack() -> list[dict[str, Any]]:
    """Example 3's cycle: Darwin Mini's two arms, the stack [relative position; midpoint], F = -5 r."""
    robot = RobotModel.shipped("darwin_mini_arms")
    stack = StackedTask(
        [
            RelativePositionTask.from_configuration(robot, "left_hand", "right_hand"),
            MidpointTask(robot, "left_hand", "right_hand"),
        ]
    )
    law = KinematicControlLaw(stack, LinearControl(5.0))
    reference = Circle(0.05, [0.35, 0.0, 0.6], 2 * np.pi / 3, "yz").sample(0.3)
    kinematics = Kinematics(robot)
    rows = list(random_configurations(robot, CYCLES))

    def cycle(q: np.ndarray) -> None:
        kinematics.update(q)
        law.compute(kinematics, reference)

    return [measure("two-arm stack (Example 3): cycle = update + compute", cycle, rows, WARMUP)]


def run() -> dict[str, Any]:
    robot, _, _ = example_1_setup()
    configurations = random_configurations(robot, CYCLES)
    rows = ours(configurations) + two_arm_stack()
    uaibot, agreement = uaibot_rows(configurations[:UAIBOT_CYCLES])
    rows += uaibot
    cycle = rows[0]["median_us"]
    stack = next(row["median_us"] for row in rows if row["label"].startswith("two-arm stack"))
    for row in uaibot:
        if not row["label"].startswith(" "):
            row["label"] += f" ({row['median_us'] / cycle:.0f}x ours)"
    notes = [
        f"KR5 full-pose task (Example 1's law and target), random q within the limits, seed {SEED}; "
        f"ours {CYCLES} cycles after {WARMUP} warm-up, uaibot {UAIBOT_CYCLES} after {UAIBOT_WARMUP}; "
        "gc off while timing.",
        *(f"{key}: {value:.3g} (over 50 configurations)" for key, value in agreement.items()),
    ]
    return {
        "name": "control_cycle",
        "title": "control cycle: KR5 full pose (update + task evaluate + damped solve)",
        "columns": COLUMNS,
        "rows": rows,
        "targets": [
            target("our cycle, median", cycle, TARGET_US, "us", at_most=True),
            target("two-arm stack cycle, median", stack, STACK_TARGET_US, "us", at_most=True),
        ],
        "agreement": agreement,
        "notes": notes,
    }


def main() -> int:
    print(render(run()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
