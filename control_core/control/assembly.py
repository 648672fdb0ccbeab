"""The controller's working objects built from its parameter values, with no ROS.

The node holds the parameters; these functions turn a full set of values into the law
(task, F, damping rule or null-space objective), the failure detection, the supervisor and
the output, and `build_controller` all of them into the one ControllerStep the node and the
core loop call, raising ValueError with a reason for values that cannot work together.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from control_core.control.configuration import (
    TaskSettings,
    make_control_function,
    make_stacked_task,
    make_task,
    stack_control_function,
)
from control_core.control.control_functions import ControlFunction
from control_core.control.control_law import KinematicControlLaw
from control_core.control.controller_step import ControllerStep
from control_core.control.failure_detection import RecoveringLaw, StallDetector
from control_core.control.joint_control import ComputedTorqueControl
from control_core.control.outputs import EffortOutput, Output, PositionOutput, VelocityOutput
from control_core.control.priorities import JointCentring, LimitDistance, Manipulability, PrioritizedControlLaw
from control_core.control.servo import FramePoseTask
from control_core.control.singularity import AdaptiveDamping, damped_law
from control_core.control.supervision import Sphere, Supervisor
from control_core.model.dynamics import RigidBodyDynamics
from control_core.model.robot_model import RobotModel, RobotModelError
from control_core.tasks import JointTask, Task


def task_settings(values: dict[str, Any]) -> list[TaskSettings]:
    """The stack's entries from the `<name>.*` values, in the order of `tasks`."""
    return [
        TaskSettings(
            name,
            values[f"{name}.type"],
            tuple(values[f"{name}.frames"]),
            values[f"{name}.aligned_axis"],
            values[f"{name}.position_components"],
            values[f"{name}.aligned_axes"],
            tuple(values[f"{name}.offset"]),
            values[f"{name}.gain"],
            values[f"{name}.saturation"],
            values[f"{name}.tolerance"],
        )
        for name in values["tasks"]
    ]


def build_law(
    robot: RobotModel,
    values: dict[str, Any],
    stack: Sequence[TaskSettings],
    end_effector_frame: str,
    start: np.ndarray | None,
) -> KinematicControlLaw | None:
    """The law the values describe; None while a stacked task waits for the first state."""
    shape = (values["sharpness"], values["exponent"])
    if stack:
        if start is None and any(entry.needs_start for entry in stack):
            # refuse bad settings now, not at the first state: the whole law at a stand-in start
            build_law(robot, values, stack, end_effector_frame, robot.initial_positions)
            return None
        task = make_stacked_task(robot, stack, start)
        control_function = stack_control_function(values["control_function"], task, stack, *shape)
    else:
        task = make_task(  # a RobotModelError is a ValueError
            robot,
            values["task"],
            end_effector_frame,
            values["aligned_axis"],
            values["position_components"],
            values["aligned_axes"],
        )
        control_function = make_control_function(
            values["control_function"], values["gain"], values["saturation"], values["tolerance"], *shape
        )
    return _law_kind(robot, values, task, control_function, end_effector_frame)


def _law_kind(
    robot: RobotModel, values: dict[str, Any], task: Task, control_function: ControlFunction, frame: str
) -> KinematicControlLaw:
    """The plain law, the singularity-robust one, either with a null-space objective."""
    damping: float | AdaptiveDamping = values["damping"]
    if values["singularity_robust"]:
        damping = AdaptiveDamping(values["damping"], values["damping_threshold"], values["damping_max"])
    elif damping <= 0.0:
        raise ValueError("damping 0 needs singularity_robust (with damping_max > 0): the solve fails at a singularity")
    objective = values["secondary_objective"]
    if objective == "none":
        return damped_law(task, control_function, damping)
    gain = values["secondary_gain"]
    objectives = {
        "joint_centring": lambda: JointCentring(robot, gain),
        "limit_distance": lambda: LimitDistance(robot, gain),
        "manipulability": lambda: Manipulability(robot, frame, gain),
    }
    return PrioritizedControlLaw(task, control_function, [objectives[objective]()], damping)


def build_recovery(values: dict[str, Any], law: KinematicControlLaw | None) -> RecoveringLaw | None:
    """The notes' remedy around the law, when failure_detection is on."""
    if not values["failure_detection"] or law is None:
        return None
    detector = StallDetector(values["stall_window"], values["stall_min_decrease"], values["convergence_tolerance"])
    return RecoveringLaw(law, detector, values["recovery_duration"], values["recovery_amplitude"], seed=0)


def build_supervisor(robot: RobotModel, values: dict[str, Any], end_effector_frame: str) -> Supervisor | None:
    """The supervisor, when supervise is on; obstacles are x, y, z, radius per sphere."""
    if not values["supervise"]:
        return None
    numbers = np.asarray(values["obstacles"], dtype=float)
    if numbers.size % 4:
        raise ValueError(f"obstacles must be x, y, z, radius per sphere, got {len(numbers)} numbers")
    spheres = [Sphere(tuple(row[:3]), row[3], f"obstacle_{i + 1}") for i, row in enumerate(numbers.reshape(-1, 4))]
    frames = values["supervised_frames"] or [end_effector_frame]
    try:
        return Supervisor(
            robot, values["joint_limit_margin"], spheres, frames, values["safety_distance"], values["command_period"]
        )
    except RobotModelError as error:
        raise ValueError(f"supervised_frames: {error}") from error


def build_output(robot: RobotModel, values: dict[str, Any], current: Output | None) -> Output:
    """The output; built once (its integral is state), but for live effort gains, which give a
    new EffortOutput going on from the current one's reference (`current` is left as it was)."""
    period, interface = values["command_period"], values["output_interface"]
    if interface == "velocity":
        return current or VelocityOutput(period)
    if interface == "position":
        return current or PositionOutput(period)
    dynamics = current.control.dynamics if isinstance(current, EffortOutput) else RigidBodyDynamics(robot)
    control = ComputedTorqueControl(dynamics, values["effort_kp"], values["effort_kd"])
    if not isinstance(current, EffortOutput):
        return EffortOutput(period, control)
    return current.with_control(control)


def build_controller(
    robot: RobotModel,
    values: dict[str, Any],
    start_positions: np.ndarray | None,
    current: ControllerStep | None = None,
) -> ControllerStep | None:
    """The whole controller step from a full set of the controller's parameter values.

    Every part is built (and so checked) before anything is returned, and nothing of
    `current` changes: a caller swaps the result in, or keeps `current` on a ValueError.
    None while a stacked task waits for the first state's q (`start_positions`), its
    settings checked all the same.

    Args:
        robot: the model the controller drives.
        values: every parameter of kinematic_controller (and the `<name>.*` of a task stack).
        start_positions: q of the first state [rad or m], None before it.
        current: the step in use, whose output (the position or effort integral) goes on.
    """
    end_effector_frame = values["end_effector_frame"] or robot.default_end_effector
    law = build_law(robot, values, task_settings(values), end_effector_frame, start_positions)
    supervisor = build_supervisor(robot, values, end_effector_frame)
    output = build_output(robot, values, current.output if current is not None else None)
    if law is None:
        return None
    velocity_limit = robot.velocity_limit if values["limit_velocity"] else None
    return ControllerStep(law, output, velocity_limit, supervisor, build_recovery(values, law))


def build_servo_steps(
    robot: RobotModel, values: dict[str, Any], output: Output, supervisor: Supervisor | None
) -> tuple[ControllerStep, ControllerStep]:
    """The steps that track Servo-style targets (control_core.control.servo): a twist's moving pose
    (FramePoseTask on end_effector_frame) and a jog's moving q_d (the joint task).

    Each has the controller's own F, damping rule (singularity_robust included) and velocity
    limit, and shares `output` and `supervisor` with the task's step, so the position or effort
    integral goes on across a switch between them and the supervisor's stops are counted once.
    No failure detection: its random motion is no answer to a teleoperator.
    """
    end_effector_frame = values["end_effector_frame"] or robot.default_end_effector
    shape = (values["sharpness"], values["exponent"])
    control_function = make_control_function(
        values["control_function"], values["gain"], values["saturation"], values["tolerance"], *shape
    )
    velocity_limit = robot.velocity_limit if values["limit_velocity"] else None
    steps = []
    for task in (FramePoseTask(robot, end_effector_frame), JointTask(robot)):
        law = _law_kind(robot, values, task, control_function, end_effector_frame)
        steps.append(ControllerStep(law, output, velocity_limit, supervisor))
    return steps[0], steps[1]
