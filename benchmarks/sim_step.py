"""The simulator's step cost on the KR5, per command interface (the core, no ROS).

One `SimulatedRobot.step()` is what robot_sim does per tick before publishing joint_states.
The sim is built as the node builds it (dt = 1 ms, the 1 kHz loop's, limits enforced, a
RigidBodyDynamics(robot, substeps=10) model, which the ideal interfaces also use for the
effort they report, one rnea per step). Before each step, untimed, a new command is set on
the interface under test, so the robot keeps moving through different configurations:
- velocity / position (ideal): u = 0.5 sin(pi t) rad/s, q_d = q_0 + 0.25 sin(pi t) rad;
- effort: tau = G(q) + K (q_d - q) - B qdot (gravity compensation and a joint PD, computed
  untimed from the state), integrated in 10 sub-steps: 10 aba calls a step;
- effort in kr5_table (robot_sim -p world:=kr5_table): the same PD motion, which stays clear of
  the table, so each sub-step runs the contact model's broad phase and finds nothing near; and a
  press: the tool held 2 mm into the table top by the PD (one contact at every sub-step: coal's
  signed distance, normal, friction and J^T f). These three rows run one step of each in turn,
  so the pressing / plain ratio is taken under the same load, and are CPU time (process_time_ns);
- velocity / position with lower_level_control: control_core.simulation.drives CascadedDrives(robot,
  DriveGains.for_robot(robot), dt / substeps, model=dynamics.model), sampled at each of the
  10 sub-steps (drive torque with G(q), then aba).
Each step is timed alone with perf_counter_ns (the three effort rows: process_time_ns) after a
warm-up, the garbage collector off.
"per sub-step" is the step's median over its 10 sub-steps; the rows below split a sub-step.

Run alone: python -m benchmarks.sim_step
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin

import benchmarks  # noqa: F401 - isolates ROS before anything starts it
from benchmarks.report import collector_off, render, statistics_us, target
from control_core.model.dynamics import RigidBodyDynamics
from control_core.model.robot_model import RobotModel
from control_core.simulation.contact import ContactModel
from control_core.simulation.drives import CascadedDrives, DriveGains
from control_core.simulation.simulator import SimulatedRobot
from control_core.world.description import World, shipped_world

ROBOT = "kuka_kr5"
DT = 0.001
SUBSTEPS = 10
IDEAL_STEPS = 20_000
DYNAMIC_STEPS = 5_000
WARMUP = 500
CALLS = 20_000
FREQUENCY = 0.5  # Hz of the commanded motion
VELOCITY_AMPLITUDE = 0.5  # rad/s
POSITION_AMPLITUDE = 0.25  # rad
HOLD_BANDWIDTH = 10.0  # rad/s of the effort row's joint PD
#: tool0 pointing down over kr5_table's table at (0.2, 0.55), the probe ball 1 mm into the top
#: (test_contact's pressing pose), and the press: 1 mm deeper along the tool's axis.
PRESS = np.array([1.2228, -1.1698, 0.2989, 0.0021, 0.8709, 1.2241])
PRESS_DEPTH = 1e-3
CONTACT_TARGET = 2.0  # contact step / plain effort step, at most

COLUMNS = [
    ("label", "what (KR5, dt 1 ms)"),
    ("median_us", "median us"),
    ("p90_us", "p90 us"),
    ("p99_us", "p99 us"),
    ("substep_us", "per sub-step us"),
    ("budget_percent", "% of 1 ms"),
    ("count", "calls"),
]


def phase(count: int) -> np.ndarray:
    """sin(2 pi f t_k) for k < count, one column per joint, joints a little out of phase."""
    t = np.arange(count)[:, None] * DT
    return np.sin(2.0 * np.pi * FREQUENCY * t + np.linspace(0.0, 1.0, 6)[None, :])


def build(
    robot: RobotModel,
    drives: bool,
    dynamics_model: bool = True,
    world: World | None = None,
    initial_positions: np.ndarray | None = None,
) -> SimulatedRobot:
    """The sim as robot_sim builds it (robot_sim/node.py RobotSimNode.configure); with `world`, its
    contact model and the wrist sensor at the end effector."""
    dynamics = RigidBodyDynamics(robot, SUBSTEPS) if dynamics_model else None
    lower_level = None
    if drives:
        lower_level = CascadedDrives(robot, DriveGains.for_robot(robot), DT / SUBSTEPS, model=dynamics.model)
    frame = robot.default_end_effector
    contact = None if world is None else ContactModel(robot, world, frame, frame)
    return SimulatedRobot(robot, DT, initial_positions, dynamics=dynamics, drives=lower_level, contact=contact)


def time_steps(sim: SimulatedRobot, before: Callable[[int], None], count: int) -> np.ndarray:
    """The time [ns] of each sim.step(); before(k) sets the k-th command, untimed."""
    times = np.empty(count, dtype=np.int64)
    clock = time.perf_counter_ns
    step = sim.step
    for index in range(count):
        before(index)
        start = clock()
        step()
        times[index] = clock() - start
    return times


def measure_steps(
    label: str, sim: SimulatedRobot, before: Callable[[int], None], count: int, substeps: int | None
) -> dict[str, Any]:
    time_steps(sim, before, WARMUP)
    with collector_off():
        times = time_steps(sim, lambda k: before(k + WARMUP), count)
    return step_row(label, sim, times, substeps)


def step_row(label: str, sim: SimulatedRobot, times: np.ndarray, substeps: int | None) -> dict[str, Any]:
    """The row of a sim's step times [ns]."""
    row = {"label": label, **statistics_us(times)}
    row["budget_percent"] = 100.0 * row["median_us"] / (DT * 1e6)
    if substeps:
        row["substep_us"] = row["median_us"] / substeps
    row["final_q"] = sim.q.tolist()
    return row


def measure_alternated(
    labels: list[str], sims: list[SimulatedRobot], befores: list[Callable[[int], None]], count: int, substeps: int
) -> list[dict[str, Any]]:
    """`measure_steps` of several sims, one step of each in turn, so that their ratios are taken
    under the same load (the machine's load drifts over a row's seconds), in CPU time
    (process_time_ns: time slices given to other processes are not counted)."""
    for sim, before in zip(sims, befores, strict=True):
        time_steps(sim, before, WARMUP)
    times = np.empty((len(sims), count), dtype=np.int64)
    clock = time.process_time_ns
    with collector_off():
        for index in range(WARMUP, WARMUP + count):
            for row, (sim, before) in enumerate(zip(sims, befores, strict=True)):
                before(index)
                start = clock()
                sim.step()
                times[row, index - WARMUP] = clock() - start
    rows = zip(labels, sims, times, strict=True)
    return [step_row(label, sim, row_times, substeps) for label, sim, row_times in rows]


def measure_calls(label: str, call: Callable[[int], object], count: int = CALLS) -> dict[str, Any]:
    """A part of a sub-step alone, over the same kind of states."""
    clock = time.perf_counter_ns
    times = np.empty(count, dtype=np.int64)
    for index in range(WARMUP):
        call(index)
    with collector_off():
        for index in range(count):
            start = clock()
            call(index)
            times[index] = clock() - start
    return {"label": label, **statistics_us(times)}


def interface_rows(robot: RobotModel) -> list[dict[str, Any]]:
    q0 = robot.initial_positions
    wave = phase(WARMUP + max(IDEAL_STEPS, DYNAMIC_STEPS))
    series = {"velocity": VELOCITY_AMPLITUDE * wave, "position": q0 + POSITION_AMPLITUDE * wave}

    def streamed(label: str, interface: str, steps: int, substeps: int | None, **options: bool) -> dict[str, Any]:
        """One interface fed series[interface][k] at step k, on a sim built with `options`."""
        sim, commands = build(robot, **options), series[interface]
        setter = getattr(sim, f"set_{interface}_command")
        return measure_steps(label, sim, lambda k: setter(commands[k]), steps, substeps)

    rows = [
        streamed("velocity (ideal): q += u dt, rnea for the effort", "velocity", IDEAL_STEPS, None, drives=False),
        streamed(
            "  same without a dynamics model (no effort reported)",
            "velocity",
            IDEAL_STEPS,
            None,
            drives=False,
            dynamics_model=False,
        ),
        streamed("position (ideal): q = q_d within the velocity limits", "position", IDEAL_STEPS, None, drives=False),
    ]

    table = shipped_world("kr5_table")
    press_jacobian = pin.computeFrameJacobian(
        robot.model, robot.model.createData(), PRESS, robot.frame_id("tool0"), pin.LOCAL_WORLD_ALIGNED
    )
    press_target = PRESS + np.linalg.solve(press_jacobian, np.array([0, 0, -PRESS_DEPTH, 0, 0, 0]))
    labels, sims, befores = [], [], []
    for label, world, start, targets in (
        (f"effort: rigid-body dynamics, {SUBSTEPS} sub-steps ({SUBSTEPS} aba)", None, q0, series["position"]),
        ("  effort in kr5_table, clear of it (contact checks)", table, q0, series["position"]),
        ("  effort pressing kr5_table's table (1 contact)", table, PRESS, np.tile(press_target, (len(wave), 1))),
    ):
        sim = build(robot, drives=False, world=world, initial_positions=start)
        dynamics = sim.dynamics
        inertia = np.diag(dynamics.mass_matrix(start))
        stiffness, damping = HOLD_BANDWIDTH**2 * inertia, 2.0 * HOLD_BANDWIDTH * inertia

        def effort_command(k: int, s: SimulatedRobot = sim, d=dynamics, kp=stiffness, kd=damping, q_d=targets) -> None:
            s.set_effort_command(d.gravity(s.q) + kp * (q_d[k] - s.q) - kd * s.velocity)

        labels.append(label)
        sims.append(sim)
        befores.append(effort_command)
    # the three in turn, step by step: the contact target is their ratio
    for row, sim in zip(measure_alternated(labels, sims, befores, DYNAMIC_STEPS, SUBSTEPS), sims, strict=True):
        row["contacts"] = 0 if sim.interaction is None else len(sim.interaction.contacts)
        rows.append(row)
    for interface in ("velocity", "position"):
        label = f"{interface} + lower_level_control drives, {SUBSTEPS} sub-steps"
        rows.append(streamed(label, interface, DYNAMIC_STEPS, SUBSTEPS, drives=True))
    return rows


def substep_rows(robot: RobotModel) -> list[dict[str, Any]]:
    """The parts of one sub-step, each alone, at states along the same motion."""
    dynamics = RigidBodyDynamics(robot, SUBSTEPS)
    wave = phase(CALLS + WARMUP)
    qs = robot.initial_positions + POSITION_AMPLITUDE * wave
    qds = VELOCITY_AMPLITUDE * wave
    taus = np.array([dynamics.gravity(q) for q in qs])
    drives = CascadedDrives(robot, DriveGains.for_robot(robot), DT / SUBSTEPS, model=dynamics.model)
    drives.set_velocity_target(qds[0])
    sim = build(robot, drives=False)
    model, data = dynamics.model, dynamics.data
    press = build(robot, drives=False, world=shipped_world("kr5_table"), initial_positions=PRESS).contact
    pressing = PRESS + 1e-4 * wave  # within the anchor's reach: the probe ball's pair alone is measured
    return [
        measure_calls(
            "  sub-step part: dynamics.acceleration (losses + aba)",
            lambda k: dynamics.acceleration(qs[k], qds[k], taus[k]),
        ),
        measure_calls("    pin.aba alone", lambda k: pin.aba(model, data, qs[k], qds[k], taus[k])),
        measure_calls("    dynamics.losses (D qd + F_c tanh(qd / v_eps))", lambda k: dynamics.losses(qds[k])),
        measure_calls("  sub-step part: drives.torque (PI, G(q), clip)", lambda k: drives.torque(qs[k], qds[k])),
        measure_calls(
            "    pin.computeGeneralizedGravity alone", lambda k: pin.computeGeneralizedGravity(model, data, qs[k])
        ),
        measure_calls("  sub-step part: _within_limits (clip q, qd)", lambda k: sim._within_limits(qs[k], qds[k])),
        measure_calls(
            "  sub-step part: contact.joint_torques pressing (broad phase, 1 contact)",
            lambda k: press.joint_torques(pressing[k], qds[k]),
        ),
        measure_calls(
            "  step part: contact.evaluate pressing (the Interaction, the sensor's wrench)",
            lambda k: press.evaluate(pressing[k], qds[k]),
        ),
        measure_calls(
            "  sub-step part: clip tau + semi-implicit Euler update",
            lambda k: (
                np.clip(taus[k], -robot.effort_limit, robot.effort_limit),
                qds[k] + taus[k] * 1e-4,
                qs[k] + qds[k] * 1e-4,
            ),
        ),
        measure_calls("  (timer + call overhead)", lambda k: None),
    ]


def run() -> dict[str, Any]:
    robot = RobotModel.shipped(ROBOT)
    rows = interface_rows(robot)
    parts = substep_rows(robot)
    by_label = {row["label"]: row for row in rows}
    effort = next(row for label, row in by_label.items() if label.startswith("effort"))
    pressing = next(row for label, row in by_label.items() if "pressing" in label)
    clear = next(row for label, row in by_label.items() if "clear of it" in label)
    drives = next(row for label, row in by_label.items() if label.startswith("velocity + lower"))
    moved = max(float(np.max(np.abs(np.asarray(row["final_q"]) - robot.initial_positions))) for row in rows)
    notes = [
        f"KR5, dt {DT * 1e3:g} ms, {SUBSTEPS} sub-steps of {DT / SUBSTEPS * 1e6:g} us, limits enforced; "
        f"{IDEAL_STEPS} ideal / {DYNAMIC_STEPS} dynamic steps after {WARMUP} warm-up, each timed alone, "
        "a new command set (untimed) before each; gc off while timing; "
        f"the robot moved up to {moved:.2f} rad from its start.",
        f"per dynamics sub-step: effort {effort['substep_us']:.1f} us, velocity with drives "
        f"{drives['substep_us']:.1f} us; '% of 1 ms' is the median step against a 1 kHz tick.",
    ]
    notes.append(
        f"contact: the pressing run ended with {pressing['contacts']} contact(s), the clear one with "
        f"{clear['contacts']}; step cost against plain effort: clear {clear['median_us'] / effort['median_us']:.2f}x, "
        f"pressing {pressing['median_us'] / effort['median_us']:.2f}x."
    )
    for row in rows:
        row.pop("final_q")
        row.pop("contacts", None)
    return {
        "name": "sim_step",
        "title": "sim step: SimulatedRobot.step() on the KR5 per interface (core, no ROS)",
        "columns": COLUMNS,
        "rows": rows + parts,
        "targets": [
            target(
                "effort step pressing the table / plain effort step, medians",
                pressing["median_us"] / effort["median_us"],
                CONTACT_TARGET,
                "x",
                at_most=True,
            )
        ],
        "notes": notes,
    }


def main() -> int:
    print(render(run()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
