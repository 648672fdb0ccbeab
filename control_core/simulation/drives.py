"""Realistic lower-level control for the simulator: a cascaded drive per joint on the dynamic model.

The ideal velocity interface (simulator.py) makes the joint velocity equal the command. A real
robot's drives do not: each joint has the cascade of the Lund notes (001, "Cascade for motion
control", "Servo control structure"), an inner velocity PI loop with anti-windup and an outer
position P loop, with velocity reference and torque feedforward:

    outer (position commands):  qd_ref = qd_ff + K_p (q_ref - q),  clamped to the velocity limit
    inner (always):              e_v = qd_ref - qd
                                 tau = K_v (e_v + (1/T_i) integral e_v dt) + G(q),
                                 clamped to the torque limit

For velocity commands the outer loop is off and qd_ref is the command (clamped to the velocity
limit). G(q) is the gravity torque, computed with pinocchio (the notes' "acc./torque
feedforward": the integral then only has to reject what the model does not know). The drive is
decentralised, one SISO loop per joint: it sees the rest of the robot (coupling, Coriolis terms)
as a disturbance, which the integral rejects ("Often cascaded PI-controllers for each joint").

A simulator uses it like a drive cabinet: commands arrive at the command rate, the drive samples
at its own, faster rate (a real velocity loop runs at 1 to 8 kHz)::

    drives = CascadedDrives(robot, DriveGains.for_robot(robot), dt=sim_dt / substeps, model=dynamics.model)
    drives.reset(q)
    # each command:   drives.set_velocity_target(u)  or  drives.set_position_target(q_ref)
    # each sub-step:  tau = drives.torque(q, qd); q, qd = <integrate the dynamics over dt / substeps>

Gains are per joint (`DriveGains`), shipped in config/drives/<robot>.yaml and otherwise derived
from the robot's inertia by `default_gains`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
import yaml

from control_core.model import robots
from control_core.model.dynamics import mass_matrix
from control_core.model.robot_model import RobotModel

#: The per-joint arrays of `DriveGains`, with their units, in the order of the YAML files.
GAIN_FIELDS = {
    "position_gain": "1/s",
    "velocity_gain": "N m s/rad",
    "integral_time": "s",
    "torque_limit": "N m",
}

#: Default velocity-loop bandwidth omega_v [rad/s] of `default_gains`.
DEFAULT_BANDWIDTH = 50.0


def drives_directory() -> Path:
    """config/drives of this install: one <robot name>.yaml of `DriveGains` per shipped robot."""
    return robots.share_directory() / "config" / "drives"


@dataclass(frozen=True, eq=False)
class DriveGains:
    """Per-joint gains of the cascaded drives, in the order of `joint_names`.

    Attributes:
        joint_names: the joints the arrays belong to (a robot's `joint_names`).
        position_gain: K_p [1/s] of the outer loop qd_ref = qd_ff + K_p (q_ref - q).
        velocity_gain: K_v [N m s/rad] of the inner PI loop.
        integral_time: T_i [s] of the inner PI loop.
        torque_limit: [N m] the drive's peak torque (the factories default it to the URDF's
            effort limits); may be inf (no saturation).
        gravity_feedforward: add G(q) to the torque (torque feedforward).

    Every array has one finite value > 0 per joint (torque_limit: > 0, inf allowed); a bad
    value raises ValueError naming the field and the joint. The arrays are read-only; change a
    field with dataclasses.replace(gains, field=...), which checks again. Two DriveGains are
    equal when their joints, arrays and flag are.
    """

    joint_names: tuple[str, ...]
    position_gain: np.ndarray
    velocity_gain: np.ndarray
    integral_time: np.ndarray
    torque_limit: np.ndarray
    gravity_feedforward: bool = True

    def __post_init__(self) -> None:
        names = tuple(str(name) for name in self.joint_names)
        object.__setattr__(self, "joint_names", names)
        if not names:
            raise ValueError("DriveGains needs at least one joint")
        for field, unit in GAIN_FIELDS.items():
            values = _joint_array(getattr(self, field), field, names)
            allow_inf = field == "torque_limit"
            for name, value in zip(names, values, strict=True):
                if np.isnan(value) or value <= 0.0 or (np.isinf(value) and not allow_inf):
                    bound = "> 0 (inf allowed)" if allow_inf else "finite and > 0"
                    raise ValueError(f"{field} of joint '{name}' must be {bound} [{unit}], got {value}")
            object.__setattr__(self, field, values)
        if not isinstance(self.gravity_feedforward, bool | np.bool_):
            raise ValueError(f"gravity_feedforward must be true or false, got {self.gravity_feedforward!r}")
        object.__setattr__(self, "gravity_feedforward", bool(self.gravity_feedforward))

    @classmethod
    def from_values(
        cls,
        robot: RobotModel,
        *,
        position_gain: object,
        velocity_gain: object,
        integral_time: object,
        torque_limit: object | None = None,
        gravity_feedforward: bool = True,
    ) -> DriveGains:
        """Gains for `robot`'s joints; a scalar is used for every joint; torque_limit defaults to the URDF's."""
        return cls(
            joint_names=tuple(robot.joint_names),
            position_gain=_broadcast(position_gain, robot.nq),
            velocity_gain=_broadcast(velocity_gain, robot.nq),
            integral_time=_broadcast(integral_time, robot.nq),
            torque_limit=robot.effort_limit if torque_limit is None else _broadcast(torque_limit, robot.nq),
            gravity_feedforward=gravity_feedforward,
        )

    @classmethod
    def from_yaml(cls, path: str | Path, robot: RobotModel) -> DriveGains:
        """Gains from a YAML file of lists in `robot`'s joint order (config/drives/*.yaml).

        Keys: position_gain, velocity_gain, integral_time, optional torque_limit (default: the
        URDF's effort limits) and gravity_feedforward (default true). A missing gain is derived
        by `default_gains(robot)` from the robot's inertia; an unknown key, a list of the wrong
        length or a bad value raises ValueError naming the file.
        """
        path = Path(path)
        try:
            content = yaml.safe_load(path.read_text())
        except (OSError, yaml.YAMLError) as error:
            raise ValueError(f"cannot read drive gains '{path}': {error}") from error
        content = {} if content is None else content
        if not isinstance(content, dict):
            raise ValueError(f"drive gains '{path}' must be a mapping of gain names to lists")
        known = {*GAIN_FIELDS, "gravity_feedforward"}
        unknown = sorted(set(content) - known)
        if unknown:
            raise ValueError(f"drive gains '{path}' has unknown keys {unknown}; the keys are {sorted(known)}")
        values = dict(content)
        values.setdefault("torque_limit", robot.effort_limit)
        values.setdefault("gravity_feedforward", True)
        missing = [field for field in GAIN_FIELDS if field not in values]
        if missing:
            try:
                derived = default_gains(robot)
            except ValueError as error:
                raise ValueError(f"drive gains '{path}' lacks {missing}, and {error}") from error
            values.update({field: getattr(derived, field) for field in missing})
        try:
            return cls(joint_names=tuple(robot.joint_names), **values)
        except ValueError as error:
            raise ValueError(f"drive gains '{path}' for robot '{robot.name}': {error}") from error

    @classmethod
    def for_robot(cls, robot: RobotModel) -> DriveGains:
        """config/drives/<robot.name>.yaml if the install has it, else `default_gains(robot)`."""
        path = drives_directory() / f"{robot.name}.yaml"
        if path.is_file():
            return cls.from_yaml(path, robot)
        return default_gains(robot)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, DriveGains):
            return NotImplemented
        return (
            self.joint_names == other.joint_names
            and self.gravity_feedforward == other.gravity_feedforward
            and all(np.array_equal(getattr(self, field), getattr(other, field)) for field in GAIN_FIELDS)
        )

    def __repr__(self) -> str:
        def show(values: np.ndarray) -> str:
            return "[" + ", ".join(f"{value:.4g}" for value in values) + "]"

        return (
            f"DriveGains(joints={list(self.joint_names)}, K_p={show(self.position_gain)} 1/s, "
            f"K_v={show(self.velocity_gain)} N m s/rad, T_i={show(self.integral_time)} s, "
            f"torque_limit={show(self.torque_limit)} N m, gravity_feedforward={self.gravity_feedforward})"
        )


def default_gains(
    robot: RobotModel,
    bandwidth: float = DEFAULT_BANDWIDTH,
    q: np.ndarray | None = None,
    gravity_feedforward: bool = True,
    model: pin.Model | None = None,
) -> DriveGains:
    """Gains from the robot's inertia, for a velocity-loop bandwidth omega_v [rad/s].

    Each joint is taken as the rigid inertia m_ii = M(q)_ii about its axis (M the joint-space
    mass matrix at q, default the robot's initial configuration, of `model`, default
    robot.model; pass the simulated dynamics' model when it carries more, e.g. the reflected
    rotor inertia as pinocchio's armature), the rest of the robot being a disturbance. Then:

    - K_v = m_ii omega_v: the P part alone gives qd/qd_ref = omega_v / (s + omega_v), time
      constant 1/omega_v.
    - T_i = 4 / omega_v: the PI loop's characteristic polynomial s^2 + omega_v s + omega_v/T_i
      is then (s + omega_v/2)^2, critically damped, and the integral removes a constant
      disturbance (gravity without feedforward, friction) within a few 1/omega_v.
    - K_p = omega_v / 5: the position loop well below the velocity loop (the cascade rule), so
      the inner loop is nearly 1 for the outer one; the closed position loop's dominant pole is
      then at about 0.16 omega_v.

    With omega_v = 50 rad/s: velocity-step rise time about 30 ms, K_p = 10 1/s (the position
    error is qd / K_p, 0.1 s of motion, without velocity feedforward). m_ii varies with q (for
    two_link_planar joint 1 from 1 to 5 kg m^2), so the bandwidth does; a sampled loop of period
    h stays well behaved while K_v h / m_ii < 1, so sample the drive at the sub-step rate
    (1 ms), not at a 10 ms command rate.

    Raises ValueError if a joint has no inertia (a URDF without masses): give its gains in
    config/drives/<robot>.yaml instead.
    """
    if not np.isfinite(bandwidth) or bandwidth <= 0.0:
        raise ValueError(f"bandwidth must be finite and > 0 [rad/s], got {bandwidth}")
    q = robot.initial_positions if q is None else np.asarray(q, dtype=float)
    model = robot.model if model is None else model
    inertia = np.diag(mass_matrix(model, model.createData(), q))
    massless = [name for name, value in zip(robot.joint_names, inertia, strict=True) if not value > 1e-9]
    if massless:
        raise ValueError(
            f"robot '{robot.name}' has no inertia about joints {massless} (its URDF carries no masses): "
            f"gains cannot be derived, give them in config/drives/{robot.name}.yaml"
        )
    return DriveGains.from_values(
        robot,
        position_gain=bandwidth / 5.0,
        velocity_gain=inertia * bandwidth,
        integral_time=4.0 / bandwidth,
        gravity_feedforward=gravity_feedforward,
    )


class CascadedDrives:
    """The drives of all joints of one robot: position P loop around a velocity PI loop, per joint.

    Args:
        robot: the model (joint order, velocity limits, gravity for the feedforward).
        gains: `DriveGains` for robot's joints.
        dt: the drive's sample period h [s]: the time between two `torque` calls.
        anti_windup: False turns anti-windup off (to show what it prevents).
        model: the pinocchio model of the simulated dynamics, for G(q) and the sample-period
            check (e.g. RigidBodyDynamics.model, which carries the armature); default robot.model.

    Anti-windup is back-calculation (tracking; Åström & Hägglund, the Lund school's standard):
    the integrator state I [N m] is also driven by the difference between the torque applied
    tau = sat(v) and the torque asked for v = K_v e_v + I (+ G(q)),

        I <- I + h (K_v/T_i e_v + (tau - v)/T_t),   T_t = T_i / 4  (= 1/omega_v for `default_gains`),

    so while the drive saturates, I settles where v stays near the limit instead of integrating
    the (large) error, and the loop leaves saturation with an integrator that fits. Chosen over
    conditional integration (freeze I while saturated) because it also unwinds an integrator
    that was already large when saturation began, has no switching logic, and sees the gravity
    feedforward inside the saturation (it is the total torque that meets the limit). Measured on
    two_link_planar, 1.5 rad position step from home, 100 N m limits: overshoot of joint 1
    0.26 rad with T_t = T_i, 0.015 with T_i/2, 0.0002 with T_i/4, 0.21 with conditional
    integration, 7.5 rad without anti-windup. T_t = T_i/4 stays well above h (h/T_t < 1/2 is
    checked), which the discrete tracking loop needs.

    Sample period: with decentralised gains the velocity loops' closed-loop rates are the
    eigenvalues of M(q)^-1 K_v, not K_v/m_ii: joint coupling spreads them (two_link_planar at
    home with `default_gains`: 27 and 360 rad/s for omega_v = 50). The loop needs
    h max(rate) < 1; the constructor checks this with `model` at the robot's initial
    configuration (if the model has inertias) and refuses a longer dt: sample the drive at the
    simulator's sub-step rate (1 ms), not at a 10 ms command rate, where the loop limit-cycles.

    Commands: `set_velocity_target` (outer loop off) or `set_position_target` (outer loop on);
    each holds until the next. `reset(q)` zeroes the integrators and holds q.
    """

    def __init__(
        self,
        robot: RobotModel,
        gains: DriveGains,
        dt: float,
        anti_windup: bool = True,
        model: pin.Model | None = None,
    ) -> None:
        if tuple(gains.joint_names) != tuple(robot.joint_names):
            raise ValueError(
                f"drive gains are for joints {list(gains.joint_names)}, robot '{robot.name}' has {robot.joint_names}"
            )
        if not np.isfinite(dt) or dt <= 0.0:
            raise ValueError(f"dt must be finite and > 0 [s], got {dt}")
        self.robot = robot
        self.gains = gains
        self.dt = float(dt)
        self.anti_windup = bool(anti_windup)
        self.model = robot.model if model is None else model
        if self.model.nq != robot.nq:
            raise ValueError(f"model has nq = {self.model.nq}, robot '{robot.name}' has {robot.nq} joints")
        self._data = self.model.createData()
        limit = np.asarray(robot.velocity_limit, dtype=float)
        #: |qd_ref| <= this [rad/s]: the URDF's velocity limits (none where the URDF gives <= 0).
        self.velocity_limit = np.where(limit > 0.0, limit, np.inf)
        self._velocity_lower = -self.velocity_limit  # the clamps' lower bounds, built once
        self._torque_lower = -gains.torque_limit
        self._integral_gain = gains.velocity_gain / gains.integral_time  # K_v / T_i [N m / rad]
        self._tracking_rate = 4.0 / gains.integral_time  # 1 / T_t [1/s]
        self._check_sample_period()
        n = robot.nq
        self.integral = np.zeros(n)  #: I [N m], the integrator state
        self.velocity_reference = np.zeros(n)  #: qd_ref [rad/s] of the last sample
        self.mode = "position"  #: "position" (outer loop on) or "velocity"
        self.position_target = np.array(robot.initial_positions, dtype=float)
        self.velocity_target = np.zeros(n)  #: qd_ff in position mode, qd_ref in velocity mode
        self._samples_since_target = 0
        self._has_previous_target = False
        self.reset(robot.initial_positions)

    def reset(self, q: np.ndarray) -> None:
        """Zero the integrators and hold the configuration q (position mode, q_ref = q, qd_ff = 0)."""
        self.integral[:] = 0.0
        self.mode = "position"
        self.position_target = self._vector(q, "q")
        self.velocity_target = np.zeros(self.robot.nq)
        self._has_previous_target = False

    def set_velocity_target(self, qd_ref: np.ndarray) -> None:
        """Velocity mode from now on: the outer loop is off and qd_ref [rad/s] is the inner loop's reference."""
        self.mode = "velocity"
        self.velocity_target = self._vector(qd_ref, "qd_ref")
        self._has_previous_target = False

    def set_position_target(self, q_ref: np.ndarray, qd_ff: np.ndarray | None = None) -> None:
        """Position mode from now on: qd_ref = qd_ff + K_p (q_ref - q).

        qd_ff [rad/s] is the velocity feedforward; None takes the finite difference of this
        target and the previous one over the time between them (drive samples times dt), zero
        for the first target after `reset` or a velocity command. Pass zeros for none.
        """
        q_ref = self._vector(q_ref, "q_ref")
        if qd_ff is not None:
            feedforward = self._vector(qd_ff, "qd_ff")
        elif self.mode == "position" and self._has_previous_target and self._samples_since_target > 0:
            feedforward = (q_ref - self.position_target) / (self._samples_since_target * self.dt)
        elif self.mode == "position" and self._has_previous_target:
            feedforward = self.velocity_target  # replaced before any sample: keep the last estimate
        else:
            feedforward = np.zeros(self.robot.nq)
        self.mode = "position"
        self.position_target = q_ref
        self.velocity_target = feedforward
        self._has_previous_target = True
        self._samples_since_target = 0

    def torque(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """One drive sample at state (q, qd): the joint torques tau [N m], |tau| <= torque_limit.

        Advances the integrators by dt; call once per sample period.
        """
        gains = self.gains
        if self.mode == "position":
            qd_ref = self.velocity_target + gains.position_gain * (self.position_target - q)
        else:
            qd_ref = self.velocity_target
        qd_ref = np.minimum(np.maximum(qd_ref, self._velocity_lower), self.velocity_limit)  # np.clip, to the bit
        error = qd_ref - qd
        demand = gains.velocity_gain * error + self.integral
        if gains.gravity_feedforward:
            demand = demand + pin.computeGeneralizedGravity(self.model, self._data, q)
        tau = np.minimum(np.maximum(demand, self._torque_lower), gains.torque_limit)
        increment = self._integral_gain * error
        if self.anti_windup:
            increment = increment + self._tracking_rate * (tau - demand)
        self.integral += self.dt * increment
        self.velocity_reference = qd_ref
        self._samples_since_target += 1
        return tau

    def velocity_loop_rates(self, q: np.ndarray) -> np.ndarray:
        """Closed-loop rates [rad/s] of the P part of the velocity loops at q: eig(M(q)^-1 K_v), ascending.

        M^-1 K_v is similar to the symmetric K_v^1/2 M^-1 K_v^1/2, so the rates are real and > 0
        for a robot with inertia; a joint without inertia (a URDF without masses) gives inf.
        """
        inertia = mass_matrix(self.model, self._data, self._vector(q, "q"))
        root = np.sqrt(self.gains.velocity_gain)
        try:
            inverse = np.linalg.inv(inertia)
        except np.linalg.LinAlgError:
            return np.full(self.robot.nq, np.inf)
        if not np.all(np.isfinite(inverse)) or np.linalg.cond(inertia) > 1e12:
            return np.full(self.robot.nq, np.inf)
        return np.linalg.eigvalsh(root[:, None] * inverse * root[None, :])

    def _check_sample_period(self) -> None:
        tracking_time = 1.0 / self._tracking_rate
        for name, value in zip(self.robot.joint_names, tracking_time, strict=True):
            if self.dt > 0.5 * value:
                raise ValueError(
                    f"integral_time of joint '{name}' is {4.0 * value} s, the anti-windup's T_t = T_i/4 needs it "
                    f"> 8 dt = {8.0 * self.dt} s"
                )
        rates = self.velocity_loop_rates(self.robot.initial_positions)
        if np.all(np.isfinite(rates)) and self.dt * rates[-1] > 1.0:
            raise ValueError(
                f"dt = {self.dt} s is too long for these velocity gains: at the initial configuration the fastest "
                f"velocity loop is {rates[-1]:.4g} rad/s and the sampled loop needs dt < {1.0 / rates[-1]:.3g} s "
                "(sample the drive at the simulator's sub-step rate, or lower velocity_gain)"
            )

    def _vector(self, values: object, what: str) -> np.ndarray:
        vector = np.array(values, dtype=float)
        if vector.shape != (self.robot.nq,):
            raise ValueError(f"{what} must have {self.robot.nq} values (joints {self.robot.joint_names}), got {vector}")
        if not np.all(np.isfinite(vector)):
            raise ValueError(f"{what} must be finite, got {vector}")
        return vector

    def __repr__(self) -> str:
        return f"CascadedDrives(robot={self.robot.name!r}, mode={self.mode!r}, dt={self.dt}, {self.gains!r})"


def _joint_array(values: object, field: str, names: tuple[str, ...]) -> np.ndarray:
    try:
        array = np.array(values, dtype=float)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{field} must be a list of numbers, one per joint {list(names)}: {error}") from error
    if array.shape != (len(names),):
        raise ValueError(f"{field} must have {len(names)} values, one per joint {list(names)}, got {values!r}")
    array.setflags(write=False)
    return array


def _broadcast(values: object, n: int) -> object:
    """A scalar repeated for every joint; anything else unchanged (DriveGains checks it)."""
    return np.full(n, float(values)) if isinstance(values, int | float | np.number) else values


__all__ = ["DEFAULT_BANDWIDTH", "CascadedDrives", "DriveGains", "default_gains", "drives_directory"]
