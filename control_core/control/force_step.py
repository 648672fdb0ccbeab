"""The controller's cycle with a force part (notes 001), the same for the node and the core loop.

    admittance, hybrid:  reference <- the compliant reference (ReferenceShaping), then the ControllerStep
    impedance:           tau = J^T (K x~ + D x~' - f_ref) + g(q), the step's law only reports r; with
                         impedance.mass the operational-space law shaping the inertia to M_d, and with
                         impedance.force_axes a PI force loop moving its reference along those axes
    none:                the ControllerStep as it is

The measured wrench comes as the sensor gives it, [f; mu] in its frame at its origin, and is
moved to the end effector's origin in world-aligned axes at the cycle's q
(force_control.wrench_at_point). The desired one is, as the contract's `external_wrench`, a
vector expressed in the axes of a frame of the model and applied at the end effector: it is
only rotated into the world's axes. A measured wrench of None
(none yet, or stale) holds the force part (force_control.AxisFilter.hold).
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from control_core.control.controller_step import ControllerStep, CycleResult
from control_core.control.force_control import (
    Admittance,
    AxisFilter,
    ForcePI,
    ForceSample,
    Impedance,
    ReferenceShaping,
    wrench_at_point,
)
from control_core.model.dynamics import RigidBodyDynamics
from control_core.model.robot_model import Kinematics, RobotModel
from control_core.references.pose_reference import PoseReference


class FrameWrench(NamedTuple):
    """A wrench [f; mu] (6,) [N, N m] expressed in a frame of the model, at its origin."""

    frame_id: int
    wrench: np.ndarray


class ForceControlledStep:
    """A ControllerStep with admittance, hybrid force/position or impedance around it.

    Args:
        step: the kinematic controller's step (its law's task must be the end effector's pose task).
        end_effector: the frame id the force acts at.
        shaping: for admittance and hybrid; impedance: for impedance; both None: no force part.
    """

    def __init__(
        self,
        step: ControllerStep,
        end_effector: int,
        shaping: ReferenceShaping | None = None,
        impedance: Impedance | None = None,
    ) -> None:
        if shaping is not None and impedance is not None:
            raise ValueError("one force scheme at a time: reference shaping or impedance")
        if impedance is not None and step.interface != "effort":
            raise ValueError(f"impedance commands torques: it needs output_interface effort, not {step.interface}")
        if shaping is not None and step.interface == "effort":
            raise ValueError("admittance and hybrid shape the reference of the velocity or position interface")
        self.step = step
        self.end_effector = end_effector
        self.shaping = shaping
        self.impedance = impedance
        self.last_sample: ForceSample | None = None

    @property
    def interface(self) -> str:
        return self.step.interface

    def at_end_effector(self, kinematics: Kinematics, wrench: FrameWrench) -> np.ndarray:
        """A wrench given at its frame's origin, world-aligned at the end effector's origin, at the snapshot's q."""
        point = kinematics.placement(self.end_effector).translation
        return wrench_at_point(kinematics.placement(wrench.frame_id), wrench.wrench, point)

    @staticmethod
    def in_world_axes(kinematics: Kinematics, wrench: FrameWrench) -> np.ndarray:
        """A wrench applied at the end effector, its components turned from its frame's axes to the world's."""
        rotation = kinematics.placement(wrench.frame_id).rotation
        return np.concatenate((rotation @ wrench.wrench[:3], rotation @ wrench.wrench[3:]))

    def compute(
        self,
        kinematics: Kinematics,
        reference: PoseReference,
        t: float,
        qd: np.ndarray | None,
        measured: FrameWrench | None,
        desired: FrameWrench | None,
    ) -> CycleResult:
        """The cycle at the snapshot's q (see the module); `last_sample` keeps the wrenches it used."""
        target = np.zeros(6) if desired is None else self.in_world_axes(kinematics, desired)
        sensed = None if measured is None else self.at_end_effector(kinematics, measured)
        if self.impedance is not None:
            loop = self.impedance.force_loop
            if loop is not None:
                reference, self.last_sample = loop.shape(kinematics, reference, sensed, target)
            else:  # impedance needs no sensor; the wrench is reported when there is one
                stale = sensed is None
                self.last_sample = ForceSample(np.zeros(6) if stale else sensed, target, np.zeros(6), stale)
            tau = self.impedance.torque(kinematics, reference, qd, target, sensed)
            task_value = self.step.law.task.evaluate(kinematics, reference).value
            return CycleResult(tau, qd, task_value, 1.0, None, None)
        if self.shaping is not None:
            reference, self.last_sample = self.shaping.shape(kinematics, reference, sensed, target)
        return self.step.compute(kinematics, reference, t, qd)

    def stop(self, q: np.ndarray, qd: np.ndarray | None = None) -> np.ndarray:
        return self.step.stop(q, qd)

    def __repr__(self) -> str:
        part = self.shaping if self.shaping is not None else self.impedance
        return f"ForceControlledStep({self.step!r}, {part!r})"


def build_force_part(robot: RobotModel, values: dict[str, Any]) -> ReferenceShaping | Impedance | None:
    """The force part `force_control` names, from the controller's parameter values; ValueError with a reason.

    The filters step once per control cycle, dt = command_period.
    """
    mode = values["force_control"]
    if mode == "none":
        return None
    if values["tasks"] or values["task"] == "joint":
        raise ValueError(
            f"force_control {mode} acts on the end effector's pose reference: it needs a pose task, "
            "not the joint task nor a task stack"
        )
    interface = values["output_interface"]
    if (mode == "impedance") != (interface == "effort"):
        needs = "effort" if mode == "impedance" else "velocity or position"
        raise ValueError(f"force_control {mode} needs output_interface {needs}, not {interface}")
    end_effector = robot.frame_id(values["end_effector_frame"] or robot.default_end_effector)
    try:
        control_frame = robot.frame_id(values["control.frame.id"] or robot.base_frame)
    except ValueError as error:
        raise ValueError(f"control.frame.id: {error}") from error
    dt = values["command_period"]
    if mode == "impedance":
        return build_impedance(robot, values, end_effector, control_frame, dt)
    if mode == "admittance":
        law: AxisFilter = Admittance(
            values["admittance.mass"],
            values["admittance.damping_ratio"],
            values["admittance.stiffness"],
            values["admittance.selected_axes"],
            dt,
        )
    else:
        law = ForcePI(
            values["hybrid.proportional_gain"],
            values["hybrid.integral_gain"],
            values["hybrid.selected_axes"],
            dt,
            values["hybrid.max_velocity"],
        )
    return ReferenceShaping(law, end_effector, control_frame)


def build_impedance(
    robot: RobotModel, values: dict[str, Any], end_effector: int, control_frame: int, dt: float
) -> Impedance:
    """The impedance: impedance.mass all 0 keeps the robot's inertia, all > 0 shapes it to M_d; impedance.force_axes
    puts a PI force loop (the hybrid.* gains) on those axes around the shaped impedance."""
    mass = np.asarray(values["impedance.mass"], dtype=float)
    force_axes = list(values["impedance.force_axes"])
    if len(force_axes) != 6:
        raise ValueError(f"impedance.force_axes must be 6 booleans (axes x, y, z, rx, ry, rz), got {force_axes}")
    if mass.shape == (6,) and np.any(mass == 0.0) and not np.all(mass == 0.0):
        raise ValueError(f"impedance.mass must be all 0 (no inertia shaping) or all > 0, got {mass.tolist()}")
    shaped = None if mass.shape == (6,) and np.all(mass == 0.0) else mass
    loop = None
    if any(force_axes):
        pi = ForcePI(
            values["hybrid.proportional_gain"],
            values["hybrid.integral_gain"],
            force_axes,
            dt,
            values["hybrid.max_velocity"],
        )
        loop = ReferenceShaping(pi, end_effector, control_frame)
    return Impedance(
        RigidBodyDynamics(robot),
        end_effector,
        control_frame,
        values["impedance.stiffness"],
        values["impedance.damping"],
        shaped,
        loop,
    )
