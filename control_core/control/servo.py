r"""Servo-style inputs (MoveIt Servo's twist and joint jog) as targets for the controller's own law.

A teleoperation command is a velocity: a twist V = [v; w] of the end effector [m/s, rad/s],
or joint velocities qdot_j [rad/s or m/s] for some joints. Each is turned into a moving
target that the controller's step tracks with its own law, damping rule, velocity limit and
supervisor (ControllerStep), so nothing of the controller's safety is bypassed:

    twist:  s_d <- s_d + v dt,   R_d <- exp(S(w) dt) R_d          (world coordinates)
            tracked by `FramePoseTask` (r = [s_e - s_d; log3(R_e R_d^T)]), with feedforward V;
    jog:    q_d,j <- q_d,j + qdot_j dt  (the others held), clamped to the position limits,
            tracked by the joint task, with feedforward qdot.

At r = 0 the law gives u = J^{+(eps)} V, MoveIt Servo's own command; the feedback F(r) removes
what the damping and the discrete step leave, so the tool keeps to the commanded line.

A target never leads the measured state by more than the command moves in one
`incoming_command_timeout` T plus a slack (|v| T + slack, |w| T + slack, |qdot_j| T + slack;
the slack is the controller's convergence_tolerance): a robot held back (velocity limit,
supervisor, damping near a singularity) does not wind its target up. When the command goes
stale (older than the timeout), the target is set to the measured state and held: the robot
stops where it is and stays, and does not run on to catch a target it never reached.

`ServoStatus` is MoveIt Servo's StatusCode (moveit_servo/utils/datatypes.hpp), with its words.
"""

from __future__ import annotations

from enum import IntEnum
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from control_core.model.robot_model import Kinematics, RobotModel
from control_core.references.joint_reference import JointReference
from control_core.references.pose_reference import PoseReference
from control_core.tasks.task import Task, TaskEvaluation


class ServoStatus(IntEnum):
    """MoveIt Servo's StatusCode values (int8 on its `~/status` topic)."""

    INVALID = -1
    NO_WARNING = 0
    DECELERATE_FOR_APPROACHING_SINGULARITY = 1
    HALT_FOR_SINGULARITY = 2
    DECELERATE_FOR_LEAVING_SINGULARITY = 3
    DECELERATE_FOR_COLLISION = 4
    HALT_FOR_COLLISION = 5
    JOINT_BOUND = 6
    POSE_ACHIEVED = 7

    @property
    def words(self) -> str:
        """Servo's own description of the code (SERVO_STATUS_CODE_MAP)."""
        return _WORDS[self]


_WORDS = {
    ServoStatus.INVALID: "Invalid",
    ServoStatus.NO_WARNING: "No warnings",
    ServoStatus.DECELERATE_FOR_APPROACHING_SINGULARITY: "Moving closer to a singularity, decelerating",
    ServoStatus.HALT_FOR_SINGULARITY: "Very close to a singularity, emergency stop",
    ServoStatus.DECELERATE_FOR_LEAVING_SINGULARITY: "Moving away from a singularity, decelerating",
    ServoStatus.DECELERATE_FOR_COLLISION: "Close to a collision, decelerating",
    ServoStatus.HALT_FOR_COLLISION: "Collision detected, emergency stop",
    ServoStatus.JOINT_BOUND: "Close to a joint bound (position or velocity), halting",
    ServoStatus.POSE_ACHIEVED: "Target pose achieved",
}

#: Along the weakest direction the damped law passes sigma^2 / (sigma^2 + eps) of the commanded
#: rate; below this fraction the motion there has all but stopped: HALT_FOR_SINGULARITY.
HALT_ATTENUATION = 0.1


class FramePoseTask(Task):
    r"""The full pose of one frame with the rotation error as a rotation vector:

        r = [ s_e(q) - s_d(t) ;  log3(E) ],   E = R_e(q) R_d(t)^T

    log3(E) = theta k is the world-frame rotation that carries R_d onto R_e. With
    dR_e/dt = S(omega_e) R_e, dR_d/dt = S(omega_d) R_d, one finds dE/dt = S(omega_e - E omega_d) E,
    and with pinocchio's Jlog3 (d log3(E)/dt = Jlog3(E) omega_body, omega_body = E^T omega_world):

        J_r = [ J_v ;  Jlog3(E) E^T J_w ],     dr/dt = [ -ds_d/dt ;  -Jlog3(E) omega_d ]

    (E^T E omega_d = omega_d). At r = 0, Jlog3 = I: J_r is the frame Jacobian [J_v; J_w] and the
    law's u = J^{+(eps)} (F(r) + [v_d; omega_d]) is the resolved-rate (Servo) command with
    feedback. Unlike the notes' axis terms 1 - a_d^T a_e, whose rows vanish at the goal, every
    row keeps its rank there, so a pure rotation command moves the tool from the first cycle.
    """

    component_names = ("position_x", "position_y", "position_z", "rotation_x", "rotation_y", "rotation_z")

    def __init__(self, robot: RobotModel, frame: str) -> None:
        self.frame = frame
        self.frame_id = robot.frame_id(frame)

    def evaluate(self, kinematics: Kinematics, reference: PoseReference) -> TaskEvaluation:
        placement = kinematics.placement(self.frame_id)
        jacobian = kinematics.jacobian(self.frame_id)
        error_rotation = placement.rotation @ reference.rotation.T
        jlog = pin.Jlog3(error_rotation)
        value = np.concatenate((placement.translation - reference.position, pin.log3(error_rotation)))
        task_jacobian = np.vstack((jacobian[:3], jlog @ error_rotation.T @ jacobian[3:]))
        feedforward = np.concatenate((-reference.linear_velocity, -jlog @ reference.angular_velocity))
        return TaskEvaluation(value, task_jacobian, feedforward, jacobian)

    def __repr__(self) -> str:
        return f"FramePoseTask(frame={self.frame!r})"


def twist_in_world(rotation: np.ndarray, linear: np.ndarray, angular: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A twist whose vectors are given in a frame with axes `rotation` (world), in world axes.

    As MoveIt Servo reads a command's frame_id: the frame gives the axes only; the velocity is
    that of the end effector (applied at its origin) whatever the frame, so v_w = R v, w_w = R w.
    """
    return rotation @ linear, rotation @ angular


def _limit_lead(lead: np.ndarray, bound: float) -> np.ndarray:
    """lead scaled down to length `bound` when longer."""
    length = float(np.linalg.norm(lead))
    return lead if length <= bound else lead * (bound / length)


class TwistTarget:
    """The desired pose (s_d, R_d) a twist stream moves, for `FramePoseTask`.

    Args:
        position, rotation: the measured pose it starts at (world) [m].
    """

    def __init__(self, position: np.ndarray, rotation: np.ndarray) -> None:
        self.position = np.array(position, dtype=float)
        self.rotation = np.array(rotation, dtype=float)
        self.linear, self.angular = np.zeros(3), np.zeros(3)  # the twist of the last sample

    def advance(
        self, linear: np.ndarray, angular: np.ndarray, dt: float, measured: pin.SE3, horizon: float, slack: float
    ) -> PoseReference:
        """The sample dt after the last one, with feedforward V = (linear, angular).

        The target moves by the last sample's twist V' over dt (what the robot was commanded over
        that interval, so a changing V leaves no lag), and keeps within |V'| `horizon` + slack of
        the measured pose.
        """
        position = self.position + self.linear * dt
        rotation = pin.exp3(self.angular * dt) @ self.rotation
        position_bound = float(np.linalg.norm(self.linear)) * horizon + slack
        position = measured.translation + _limit_lead(position - measured.translation, position_bound)
        rotation_lead = pin.log3(rotation @ measured.rotation.T)
        limited = _limit_lead(rotation_lead, float(np.linalg.norm(self.angular)) * horizon + slack)
        if limited is not rotation_lead:
            rotation = pin.exp3(limited) @ measured.rotation
        self.position, self.rotation = position, rotation
        self.linear, self.angular = np.array(linear, dtype=float), np.array(angular, dtype=float)
        return PoseReference(position, rotation, self.linear, self.angular)

    def hold(self) -> PoseReference:
        """The target at rest."""
        return PoseReference(self.position, self.rotation)


class JogTarget:
    """The desired joint positions q_d a joint jog stream moves, for the joint task.

    Args:
        positions: the measured q it starts at [rad or m].
        lower, upper: the position limits q_d is kept within.
    """

    def __init__(self, positions: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> None:
        self.positions = np.array(positions, dtype=float)
        self.lower, self.upper = lower, upper
        self.velocities = np.zeros_like(self.positions)  # the feedforward of the last sample
        self.at_bound = False

    def advance(
        self, velocities: np.ndarray, dt: float, measured: np.ndarray, horizon: float, slack: float
    ) -> JointReference:
        """The sample dt after the last one, with feedforward qdot: q_d moves by the last sample's
        qdot' over dt, within |qdot'| `horizon` + slack of q and within the limits; a joint at a
        limit gets zero feedforward and stops there."""
        reach = np.abs(self.velocities) * horizon + slack
        wanted = np.clip(self.positions + self.velocities * dt, measured - reach, measured + reach)
        positions = np.clip(wanted, self.lower, self.upper)
        at_limit = (positions <= self.lower) & (velocities < 0.0) | (positions >= self.upper) & (velocities > 0.0)
        self.at_bound = bool(np.any(at_limit))
        self.positions = positions
        self.velocities = np.where(at_limit, 0.0, velocities)
        return JointReference(positions, self.velocities, np.zeros_like(positions))

    def hold(self) -> JointReference:
        """The target at rest."""
        zero = np.zeros_like(self.positions)
        return JointReference(self.positions, zero, zero)


class ServoCommand(NamedTuple):
    """The latest accepted servo command.

    Attributes:
        kind: 'twist' or 'jog'.
        time_ns: when it was given [ns] (the message's stamp, or its arrival).
        linear, angular: the twist [m/s, rad/s] in the axes of frame `frame_id` ('twist').
        frame_id: the model's frame index; None: the base frame (world axes).
        velocities: qdot (n,), zero for joints not named ('jog').
    """

    kind: str
    time_ns: int
    linear: np.ndarray | None = None
    angular: np.ndarray | None = None
    frame_id: int | None = None
    velocities: np.ndarray | None = None


def singularity_status(
    sigma_min: float, damping: float, threshold: float, previous_sigma_min: float | None
) -> ServoStatus:
    """Servo's singularity codes from the controller's own measure, sigma_min of the frame Jacobian.

    Below `threshold` (the controller's damping_threshold) the damped law slows the motion
    along the weakest direction to sigma^2 / (sigma^2 + eps): DECELERATE_FOR_APPROACHING_SINGULARITY
    while sigma_min falls, DECELERATE_FOR_LEAVING_SINGULARITY while it rises, and
    HALT_FOR_SINGULARITY once that fraction is under HALT_ATTENUATION.
    """
    if sigma_min >= threshold:
        return ServoStatus.NO_WARNING
    if damping > 0.0 and sigma_min * sigma_min / (sigma_min * sigma_min + damping) < HALT_ATTENUATION:
        return ServoStatus.HALT_FOR_SINGULARITY
    if previous_sigma_min is not None and sigma_min > previous_sigma_min:
        return ServoStatus.DECELERATE_FOR_LEAVING_SINGULARITY
    return ServoStatus.DECELERATE_FOR_APPROACHING_SINGULARITY


def cycle_status(
    verdict_allowed: bool | None,
    verdict_reason: str,
    velocity_scale: float,
    at_joint_bound: bool,
    singularity: ServoStatus,
) -> ServoStatus:
    """The one code for a servo cycle, the most urgent first: the supervisor's stop (an obstacle:
    HALT_FOR_COLLISION; a joint-limit margin: JOINT_BOUND), HALT_FOR_SINGULARITY, a position or
    velocity bound (jog target at a limit, u scaled to the velocity limits: JOINT_BOUND), then
    the decelerating singularity codes."""
    if verdict_allowed is False:
        stops = [part for part in verdict_reason.split("; ") if part.startswith("stop: ")]
        # the supervisor's joint texts read "... from its lower limit ...", its obstacle texts "... m from <name>"
        if all(" limit " in part for part in stops) and stops:
            return ServoStatus.JOINT_BOUND
        return ServoStatus.HALT_FOR_COLLISION
    if singularity == ServoStatus.HALT_FOR_SINGULARITY:
        return singularity
    if at_joint_bound or velocity_scale < 1.0:
        return ServoStatus.JOINT_BOUND
    return singularity
