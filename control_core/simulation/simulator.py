"""The simulated robot's core: state, command checks, the four command interfaces and
their integration, with no ROS.

Interfaces (notes 000), the last command stream received is the active one:
- velocity: the notes' ideal lower-level controller, qdot = u, so q(t + dt) = q(t) + u dt;
- position: q goes to q_d (the notes' q = q_d), at most at the joint velocity limits;
- pose: the end-effector pose H_d; the sim solves IK on its model (a vendor's pose
  interface) and moves there through the position interface;
- effort: joint torques tau, and the rigid-body dynamics H(q) qdd + C qd + G = tau - D qd
  - friction are integrated at sub-steps finer than dt.
With `drives` (realistic lower-level control, notes 001), velocity and position commands go
through per-joint cascaded controllers that compute torques for the same dynamics.

Contact and pushes (`contact`, control_core.simulation.contact): the world's contact forces and
a user's `ExternalWrench` on the end effector act on the robot as joint torques tau_env = J^T f.
On the effort interface and with the drives they enter the rigid-body dynamics at every sub-step,
H qdd + C qd + G = tau + tau_env - losses. On the ideal velocity, position and pose interfaces the
robot is position-stiff, as an industrial robot: it moves as commanded whatever pushes it, the
contact force is what the environment's spring gives at the commanded motion, and the effort
reported is what the motors then deliver, the motion's inverse dynamics minus tau_env.
The wrist sensor (`wrench_sensor`) reads the environment's wrench on the bodies beyond its frame
at every step (`measured_wrench`).

Limits: positions stay within [lower, upper], velocities within the velocity limits and
torques within the effort limits; every clamped command is counted.
Passive joints (effort limit 0 in the URDF, `RobotModel.actuated` False): the effort interface
applies no torque there; an effort command asking for one is clamped to zero there and counted
in `passive_torque_commands` (besides `clamped`). A joint with no motor cannot follow a
kinematic command either, so on such a robot the ideal velocity, position and pose interfaces
refuse every command (`CommandRejected`, counted as rejected, naming the joints and pointing to
the effort interface); with `drives` they are torque loops, which apply none at a passive joint,
and are taken. Until its first command the robot holds its start (the brake a real one has).

The watchdog: velocity and effort commands are rates and torques held by zero-order hold, so
a stream that goes quiet must stop the robot (`expire`); position and pose commands are
setpoints, reached and held with no timeout, as ros2_control's forward position controller
does. `STREAMED_INTERFACES` are the ones watched by default; `watched_interfaces` reads a
user's choice.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from enum import StrEnum
from typing import TYPE_CHECKING

import numpy as np

from control_core.model.robot_model import RobotModel
from control_core.references.pose_reference import PoseReference
from control_core.time import seconds

if TYPE_CHECKING:
    from control_core.inverse_kinematics import InverseKinematics
    from control_core.model.dynamics import RigidBodyDynamics
    from control_core.simulation.contact import ContactModel, ExternalWrench, Interaction
    from control_core.simulation.drives import CascadedDrives
    from control_core.simulation.wrench_sensor import WrenchSensor


class CommandRejected(ValueError):
    """A command the robot refuses; the message is the one-line reason."""


class Interface(StrEnum):
    VELOCITY = "velocity"
    POSITION = "position"
    POSE = "pose"
    EFFORT = "effort"


#: The interfaces whose commands are rates or torques, watched by default.
STREAMED_INTERFACES = frozenset({Interface.VELOCITY, Interface.EFFORT})


def watched_interfaces(names: Iterable[str]) -> frozenset[Interface]:
    """The interfaces named (any of velocity, position, pose, effort), or ValueError with the reason."""
    names = list(names)
    unknown = [name for name in names if name not in {interface.value for interface in Interface}]
    if unknown:
        raise ValueError(f"unknown interfaces {unknown}: each must be one of {', '.join(Interface)}")
    return frozenset(Interface(name) for name in names)


@dataclass
class CommandCounters:
    """How many commands were taken, refused and clamped to the limits."""

    accepted: int = 0
    rejected: int = 0
    clamped: int = 0


@dataclass
class InterfaceCounters:
    """CommandCounters per interface, and their sums."""

    by_interface: dict[Interface, CommandCounters] = field(
        default_factory=lambda: {interface: CommandCounters() for interface in Interface}
    )

    def __getitem__(self, interface: Interface) -> CommandCounters:
        return self.by_interface[interface]

    @property
    def accepted(self) -> int:
        return sum(c.accepted for c in self.by_interface.values())

    @property
    def rejected(self) -> int:
        return sum(c.rejected for c in self.by_interface.values())

    @property
    def clamped(self) -> int:
        return sum(c.clamped for c in self.by_interface.values())


def _same_pose(a: PoseReference, b: PoseReference) -> bool:
    return np.array_equal(a.position, b.position) and np.array_equal(a.rotation, b.rotation)


def checked_vector(values: object, size: int, what: str) -> np.ndarray:
    """values as a float array of `size` finite numbers, or `CommandRejected` with the reason."""
    try:
        vector = np.asarray(values, dtype=float)
    except (TypeError, ValueError, OverflowError) as error:
        raise CommandRejected(f"{what} is not a list of numbers: {error}") from error
    if vector.ndim != 1 or vector.size != size:
        raise CommandRejected(f"{what} has {vector.size} values, the robot has {size} joints")
    if not np.isfinite(vector).all():
        bad = [i for i, value in enumerate(vector) if not np.isfinite(value)]
        raise CommandRejected(f"{what} has non-finite values at joints {bad}")
    return vector


def _kinematic_refusal(robot: RobotModel, drives: CascadedDrives | None) -> str:
    """Why velocity, position and pose commands are refused on this robot, or '': the ideal
    interfaces set q or qdot of every joint, which a joint with no motor cannot follow."""
    if drives is not None or not robot.passive_joints:
        return ""
    passive = robot.passive_joints
    joints = f"joint {passive[0]} is" if len(passive) == 1 else f"joints {', '.join(passive)} are"
    return f"{joints} passive (no motor) and cannot follow it; drive this robot with effort_commands"


def _effort_refusal(robot: RobotModel, dynamics: RigidBodyDynamics | None, q: np.ndarray) -> str:
    """Why the rigid-body dynamics cannot be integrated for this model, or '': a joint that moves
    no inertia (a URDF without <inertial>, and no rotor inertia) has H_jj = 0, and qdd = H^-1 tau
    is then NaN."""
    if dynamics is None:
        return "this sim has no dynamics model: effort commands need one"
    diagonal = np.diag(dynamics.mass_matrix(q))
    massless = [name for name, inertia in zip(robot.joint_names, diagonal, strict=True) if not inertia > 1e-12]
    if massless:
        return (
            f"the model has no inertia for joints {massless} (no <inertial> in the URDF): "
            "effort commands need the links' masses"
        )
    return ""


class SimulatedRobot:
    """A robot with velocity, position, pose and effort interfaces, stepped by dt.

    Args:
        robot: the model (joint order, limits, inertias).
        dt: step [s], > 0.
        initial_positions: q(0); default the robot's own.
        enforce_limits: keep q, qdot and tau within the URDF limits (a real robot's drives
            do); False gives the notes' ideal integrator, which UAIBot's examples assume
            (the velocity and position interfaces are then not clamped).
        dynamics: the rigid-body model; needed by the effort interface, the drives and the
            effort watchdog's gravity-compensated hold.
        inverse_kinematics: the solver of the pose interface.
        drives: per-joint cascaded control for the velocity and position interfaces, sampled
            at the dynamics' sub-steps (built with dt / substeps).
        contact: the world's contact and the push on the end effector; None: neither.
        wrench_sensor: the wrist sensor's imperfections (the frame is the contact model's);
            None: the reading is the true wrench.
    """

    def __init__(
        self,
        robot: RobotModel,
        dt: float,
        initial_positions: np.ndarray | None = None,
        enforce_limits: bool = True,
        dynamics: RigidBodyDynamics | None = None,
        inverse_kinematics: InverseKinematics | None = None,
        drives: CascadedDrives | None = None,
        contact: ContactModel | None = None,
        wrench_sensor: WrenchSensor | None = None,
    ) -> None:
        if not np.isfinite(dt) or dt <= 0.0:
            raise ValueError(f"dt must be finite and > 0, got {dt}")
        if drives is not None and dynamics is None:
            raise ValueError("drives need the dynamics model")
        self.robot = robot
        self.dt = float(dt)
        self.dt_ns = round(self.dt * 1e9)
        if self.dt_ns < 1:
            raise ValueError(f"dt must be at least 1 ns, got {dt}")
        self.enforce_limits = enforce_limits
        self.dynamics = dynamics
        self.inverse_kinematics = inverse_kinematics
        self.drives = drives
        start = robot.initial_positions if initial_positions is None else initial_positions
        self.q = checked_vector(start, robot.nq, "initial_positions").copy()
        if enforce_limits and np.any((self.q < robot.lower) | (self.q > robot.upper)):
            raise ValueError(
                f"initial_positions {self.q.tolist()} are outside the joint limits "
                f"[{robot.lower.tolist()}, {robot.upper.tolist()}]"
            )
        #: Why effort commands are refused on this model ('' when they are taken).
        self.effort_refusal = _effort_refusal(robot, dynamics, self.q)
        if drives is not None and self.effort_refusal:
            raise ValueError(f"lower-level control (the drives) integrates the dynamics, but {self.effort_refusal}")
        #: Why velocity, position and pose commands are refused on this robot ('' when they are taken).
        self.kinematic_refusal = _kinematic_refusal(robot, drives)
        self.velocity = np.zeros(robot.nq)
        self.effort = np.zeros(robot.nq)
        self.steps = 0
        self.counters = InterfaceCounters()
        self.interface = Interface.VELOCITY
        self.holding = False  # the watchdog's hold: no command stream is active
        self._velocity_command = np.zeros(robot.nq)
        self._position_target = self.q.copy()
        self._effort_command = np.zeros(robot.nq)
        self._hold_positions = self.q.copy()
        self._pose_solution: tuple[PoseReference, np.ndarray] | None = None
        # The bounds the hot path clamps to, built once (np.minimum(np.maximum(x, lower), upper)
        # is np.clip to the bit, NaN and signed zeros included, at a third of its cost).
        self._velocity_lower = -robot.velocity_limit
        self._step_upper = robot.velocity_limit * self.dt  # the position interface's reach in one dt
        self._step_lower = -self._step_upper
        self._effort_lower = -robot.effort_limit
        self._passive = ~robot.actuated
        #: Effort commands that asked for torque at a passive joint (it was clamped to zero there).
        self.passive_torque_commands = 0
        self._effort_torque = self._effort_clamp(self._effort_command)
        self.contact = contact
        self.wrench_sensor = wrench_sensor
        #: The push held on the end effector (None: none) and the sim time [ns] it ends (None: never).
        self.push: ExternalWrench | None = None
        self.push_end_ns: int | None = None
        self.push_counters = CommandCounters()
        self.contact_steps = 0  #: steps that ended with at least one contact
        self._interaction: Interaction | None = None
        self._interaction_state: tuple[np.ndarray, np.ndarray] | None = None
        self._sense()

    # Time --------------------------------------------------------------------------------
    @property
    def time_ns(self) -> int:
        """Simulated time [ns] = steps dt, exact (what the stamps carry)."""
        return self.steps * self.dt_ns

    @property
    def time(self) -> float:
        """Simulated time [s], converted from `time_ns` as every stamp is."""
        return seconds(self.time_ns)

    # Commands ----------------------------------------------------------------------------
    def _take(self, interface: Interface, values: object, what: str) -> np.ndarray:
        if self.kinematic_refusal and interface is not Interface.EFFORT:
            self._refuse_kinematic(interface, what)
        try:
            command = checked_vector(values, self.robot.nq, what)
        except CommandRejected:
            self.counters[interface].rejected += 1
            raise
        return command

    def _refuse_kinematic(self, interface: Interface, what: str) -> None:
        self.counters[interface].rejected += 1
        raise CommandRejected(f"{what} refused: {self.kinematic_refusal}")

    def _clamped(self, interface: Interface, command: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
        """command within [lower, upper]; a command that needed clamping is counted."""
        if ((command < lower) | (command > upper)).any():
            self.counters[interface].clamped += 1
            return np.minimum(np.maximum(command, lower), upper)
        return command

    def _effort_clamp(self, tau: np.ndarray) -> np.ndarray:
        """tau within the effort limits (what every sub-step applies)."""
        return np.minimum(np.maximum(tau, self._effort_lower), self.robot.effort_limit)

    def _select(self, interface: Interface) -> None:
        """Make `interface` the active one; the state is continuous, so nothing jumps."""
        self.counters[interface].accepted += 1
        if interface is not self.interface and self.drives is not None:
            self.drives.reset(self.q)
        self.interface = interface
        self.holding = False

    def set_velocity_command(self, values: object) -> None:
        """Hold u = values [rad/s or m/s] from now on; a bad command raises `CommandRejected`
        and changes nothing."""
        command = self._take(Interface.VELOCITY, values, "velocity command")
        if self.enforce_limits:
            command = self._clamped(Interface.VELOCITY, command, self._velocity_lower, self.robot.velocity_limit)
        self._select(Interface.VELOCITY)
        self._velocity_command = command
        if self.drives is not None:
            self.drives.set_velocity_target(command)

    def set_position_command(self, values: object) -> None:
        """Go to q_d = values [rad or m], clamped into the position limits."""
        target = self._take(Interface.POSITION, values, "position command")
        self._set_position_target(target, Interface.POSITION)

    def _set_position_target(self, target: np.ndarray, interface: Interface) -> None:
        if self.enforce_limits:
            target = self._clamped(interface, target, self.robot.lower, self.robot.upper)
        self._select(interface)
        self._position_target = target
        if self.drives is not None:
            self.drives.set_position_target(target)

    def set_effort_command(self, values: object) -> None:
        """Apply tau = values [N m or N] from now on, clamped to the effort limits (0 at a passive joint)."""
        if self.effort_refusal:
            self.counters[Interface.EFFORT].rejected += 1
            raise CommandRejected(self.effort_refusal)
        command = self._take(Interface.EFFORT, values, "effort command")
        if command[self._passive].any():
            self.passive_torque_commands += 1
        command = self._clamped(Interface.EFFORT, command, self._effort_lower, self.robot.effort_limit)
        self._select(Interface.EFFORT)
        self._effort_command = command
        self._effort_torque = self._effort_clamp(command)  # the sub-steps' tau, clamped once per command

    def set_pose_command(self, target: PoseReference) -> np.ndarray:
        """Solve IK for the end-effector pose and go there through the position interface.

        Returns the joint target; an unreachable pose raises `CommandRejected` with the
        solver's reason and the robot keeps doing what it did.
        """
        if self.kinematic_refusal:
            self._refuse_kinematic(Interface.POSE, "pose command")
        if self.inverse_kinematics is None:
            self.counters[Interface.POSE].rejected += 1
            raise CommandRejected("this sim has no inverse kinematics: pose commands need one")
        if self._pose_solution is not None and _same_pose(self._pose_solution[0], target):
            positions = self._pose_solution[1]  # a stream repeating its pose: the same joint goal
        else:
            result = self.inverse_kinematics.solve(target, self.q)
            if not result.success:
                self.counters[Interface.POSE].rejected += 1
                raise CommandRejected(f"pose refused: {result.reason}")
            positions = result.positions
            self._pose_solution = (target, positions)
        self._set_position_target(positions, Interface.POSE)
        return positions

    def expire(self) -> None:
        """The watchdog: the active stream went stale (the caller decides which interfaces it
        watches, see `STREAMED_INTERFACES`). The robot stops at once (as a drive's
        brake ramp would, in one step) and holds: velocity goes to zero, position and pose
        hold where the robot is, effort holds the pose with gravity compensation."""
        self.holding = True
        self.velocity = np.zeros(self.robot.nq)
        self._hold_positions = self.q.copy()
        self._velocity_command = np.zeros(self.robot.nq)
        self._position_target = self.q.copy()
        if self.dynamics is not None:
            inertia = np.diag(self.dynamics.mass_matrix(self.q))
            self._hold_stiffness, self._hold_damping = 100.0 * inertia, 20.0 * inertia
        if self.drives is not None:
            self.drives.reset(self.q)

    def set_external_wrench(self, push: ExternalWrench, timeout: float = 0.0) -> None:
        """Hold `push` on the end effector from now on, for `timeout` seconds of sim time (0: until
        the next one); a push with non-finite values raises `CommandRejected` and changes nothing."""
        if self.contact is None:
            self.push_counters.rejected += 1
            raise CommandRejected("this sim has no contact model: external wrenches need one")
        if not (np.isfinite(push.force).all() and np.isfinite(push.torque).all()):
            self.push_counters.rejected += 1
            raise CommandRejected(
                f"external wrench has non-finite values: force {push.force.tolist()}, torque {push.torque.tolist()}"
            )
        self.push_counters.accepted += 1
        self.push = push
        self.push_end_ns = self.time_ns + round(timeout * 1e9) if timeout > 0.0 else None
        self._interaction_state = None  # the torques change with the push

    @property
    def interaction(self) -> Interaction | None:
        """The environment's action at the current state (None: no contact model)."""
        return self._interaction

    @property
    def measured_wrench(self) -> np.ndarray:
        """The wrist sensor's reading (6,) [N, N m] at the current state (zeros without a contact model)."""
        return self._measured_wrench

    def _environment_torques(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray | None:
        """tau_env at (q, qd) (None: nothing can act), reusing the evaluation of the same state."""
        if self.contact is None or (self.push is None and not self.contact.has_pairs):
            return None
        state = self._interaction_state
        # the state is kept by reference, so the same arrays are the same state (and cost no comparison)
        if state is None or not (
            (state[0] is q or np.array_equal(state[0], q)) and (state[1] is qd or np.array_equal(state[1], qd))
        ):
            self._interaction = self.contact.evaluate(q, qd, self.push)
            self._interaction_state = (q, qd)
        return self._interaction.joint_torques

    def _sense(self) -> None:
        """The interaction at the current state and the sensor's reading of it."""
        if self._environment_torques(self.q, self.velocity) is None:
            self._interaction = None if self.contact is None else self.contact.idle
            self._interaction_state = None
            wrench = np.zeros(6)
        else:
            wrench = self._interaction.sensor_wrench
        if self._interaction is not None and self._interaction.contacts:
            self.contact_steps += 1
        self._measured_wrench = wrench if self.wrench_sensor is None else self.wrench_sensor.measure(wrench)

    # Integration -------------------------------------------------------------------------
    def step(self) -> None:
        """Advance one dt on the active interface, then t <- t + dt; a push whose time is up ends."""
        q_before = self.q
        if self.interface is Interface.EFFORT:
            if self.holding:
                self._integrate_dynamics(self._hold_torque)
            else:
                self._integrate_dynamics(constant_torque=self._effort_torque)
        elif self.drives is not None:
            self._integrate_dynamics(self.drives.torque)  # sampled at every sub-step
        elif self.interface is Interface.VELOCITY:
            self._move(self._velocity_command)
        else:  # position and pose: q = q_d, at most at the velocity limits
            step = self._position_target - q_before
            if self.enforce_limits:
                step = np.minimum(np.maximum(step, self._step_lower), self._step_upper)
            self._move(step / self.dt, q_before + step)
        self.steps += 1
        if self.push_end_ns is not None and self.time_ns >= self.push_end_ns:
            self.push, self.push_end_ns, self._interaction_state = None, None, None
        self._sense()

    def _move(self, velocity: np.ndarray, q_next: np.ndarray | None = None) -> None:
        """A kinematic step q <- q + qdot dt (qdot is what the ideal interface commands; q_next
        when given exactly), stopped at the position limits; the effort reported is the
        inverse dynamics of the motion."""
        if q_next is None:
            q_next = self.q + velocity * self.dt
        if self.enforce_limits:
            clamped = np.minimum(np.maximum(q_next, self.robot.lower), self.robot.upper)
            stopped = clamped != q_next
            if stopped.any():
                velocity = np.where(stopped, (clamped - self.q) / self.dt, velocity)
                q_next = clamped
        if self.dynamics is not None:
            self.effort = self.dynamics.inverse_dynamics(q_next, velocity, (velocity - self.velocity) / self.dt)
            environment = self._environment_torques(q_next, velocity)
            if environment is not None:
                self.effort = self.effort - environment  # the motors hold against the environment too
        self.q, self.velocity = q_next, velocity

    def _integrate_dynamics(self, torque_of=None, constant_torque: np.ndarray | None = None) -> None:
        """Sub-steps of the rigid-body dynamics with tau = torque_of(q, qd) at each, clamped to
        the effort limits, or tau = constant_torque (already clamped) at every one, plus the
        environment's tau_env(q, qd) at each; positions and velocities kept within their limits.
        The effort reported is the motors' tau."""
        dynamics = self.dynamics
        substeps = dynamics.substeps
        h = self.dt / substeps
        q, qd = self.q, self.velocity
        tau = constant_torque
        # the first sub-step's state is the one `_sense` evaluated; the others need tau_env alone,
        # from the pairs the contact model's broad phase (anchored by that evaluation) keeps
        environment = self._environment_torques(q, qd)
        contact = None if environment is None else self.contact
        for substep in range(substeps):
            if torque_of is not None:
                tau = self._effort_clamp(torque_of(q, qd))
            if substep and contact is not None:
                environment = contact.joint_torques(q, qd, self.push)
            q, qd = dynamics.substep(q, qd, tau if environment is None else tau + environment, h)
            if self.enforce_limits:
                q, qd = self._within_limits(q, qd)
        self.q, self.velocity, self.effort = q, qd, tau

    def _within_limits(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """At a position limit the joint stops (its velocity into the limit is zeroed); speeds
        are clamped to the velocity limits. (Checked before clamping: this runs every sub-step.)"""
        lower, upper = self.robot.lower, self.robot.upper
        at_lower, at_upper = q <= lower, q >= upper
        if at_lower.any() or at_upper.any():
            q = np.minimum(np.maximum(q, lower), upper)
            qd = np.where((at_lower & (qd < 0)) | (at_upper & (qd > 0)), 0.0, qd)
        limit = self.robot.velocity_limit
        if (np.abs(qd) > limit).any():
            qd = np.minimum(np.maximum(qd, -limit), limit)
        return q, qd

    def _hold_torque(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """tau = G(q) + K (q_hold - q) - B qdot: gravity compensation with a stiff, critically
        damped spring (10 rad/s natural frequency on the mass matrix's diagonal at q_hold)."""
        return self.dynamics.gravity(q) + self._hold_stiffness * (self._hold_positions - q) - self._hold_damping * qd
