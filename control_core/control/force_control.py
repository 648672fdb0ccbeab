r"""Force control around the kinematic controller: admittance, hybrid force/position, impedance (notes 001).

Wrenches are 6-vectors gamma = [f; mu] (force [N], moment [N m]). The measured wrench f_m
(the wrist sensor's) and the desired one f_ref (`wrench_reference`) are both the wrench the
environment exerts on the tool, so that f_m - f_ref = 0 is the goal; the notes' gamma, the
wrench the tool exerts on the environment, is their negative. Both are moved to the end
effector's origin, in world-aligned axes, by `wrench_at_point`, and read per axis in the
task frame (`control.frame.id`, evaluated at the current q as ros2_controllers'
admittance_controller does): w = R_t^T (f_m - f_ref) per linear and angular block, with the
axes x, y, z, rx, ry, rz of the task frame.

Admittance (velocity and position interfaces; Hogan's F(s) = (M_d s^2 + K_d s + K_p) X~(s)
with the force as input): per selected axis i, the offset e_i of the compliant reference
from the pose reference obeys

    M_i e_i'' + D_i e_i' + K_i e_i = w_i,    D_i = 2 zeta_i sqrt(M_i K_i)

(ros2_controllers' `admittance.mass`, `damping_ratio`, `stiffness`, `selected_axes`; with
K_i = 0 its D_i is 0 too, as theirs). With the pose reference x_ref held, x = x_ref + e is
the issue's M_d x'' + D_d x' + K_d (x - x_ref) = f_m - f_ref, whose rest is
x_ss = x_ref + (f_m - f_ref) / K_d.

Hybrid force/position (the notes' direct force control closed outside a velocity-controlled
robot, with a selection matrix S in the task frame): along force-controlled axes a PI force
loop gives the velocity

    e_i' = k_P,i w_i + k_I,i integral(w_i) dt,

along the others e_i = 0 and the pose reference rules (the artificial constraints: the
peg-in-hole's f_z, mu_x, mu_y force-controlled, the rest position-controlled). With a
position-stiff robot and a contact of stiffness k, f' = -k e', so the loop rests only at
w = 0: the contact force equals f_ref.

Both are linear per axis, x' = A x + B w; each control cycle advances the state over dt with
w held (zero-order hold), exactly: [x(t + dt); w] = expm([[A, B], [0, 0]] dt) [x(t); w]
(scipy.linalg.expm, once per parameter set). The cycle at t_k measures w_k, advances to
t_k + dt and hands the pose task the reference

    s_c = s_ref + R_t e_lin,   R_c = Exp(R_t e_ang) R_ref,
    v_c = v_ref + R_t e_lin',  omega_c = omega_ref + R_t e_ang'

(and the accelerations likewise), so the task's feedforward carries the filter's motion.
When the measured wrench goes stale the filter stops: the offset is held, its velocity set
to zero, the integral kept.

Impedance (effort interface, no sensor needed): with x~ = [s_d - s_e; log(R_d R_e^T)] and
x~' = [v_d; omega_d] - J qd,

    tau = J^T (K x~ + D x~' - f_ref) + g(q),   K = diag_t(K_p), D = diag_t(K_d) in the task frame,

J the end effector's geometric Jacobian (world-aligned) and g(q) pinocchio's gravity. At rest
against the environment, tau = g - J^T f_m gives f_m = f_ref + K x~ (kineto-static duality
tau = J^T gamma): on an axis with zero stiffness the contact wrench is f_ref. The robot's own
inertia stays. With M_d (`impedance.mass`) the operational-space law shapes it, using the sensor:
M_d e'' + D e' + K e = f_m - f_ref for e = x - x_d, the admittance's model on the effort interface
(see Impedance); a ForcePI on `impedance.force_axes` then moves its reference as in hybrid control.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import NamedTuple

import numpy as np
import pinocchio as pin
import scipy.linalg

from control_core.model.dynamics import RigidBodyDynamics
from control_core.model.robot_model import Kinematics
from control_core.references.pose_reference import PoseReference

#: The task frame's axes, in the order of every per-axis parameter (ros2_controllers' order).
AXES = ("x", "y", "z", "rx", "ry", "rz")
FORCE_MODES = ("none", "admittance", "hybrid", "impedance")


def _six(name: str, values: object, minimum: float = 0.0) -> np.ndarray:
    """Six finite numbers >= minimum, one per axis, or a ValueError naming the parameter."""
    array = np.asarray(values, dtype=float)
    if array.shape != (6,) or not np.all(np.isfinite(array)) or np.any(array < minimum):
        raise ValueError(
            f"{name} must be 6 finite numbers >= {minimum:g} (axes {', '.join(AXES)}), "
            f"got {np.asarray(values).tolist()}"
        )
    return array


def _selection(name: str, values: object) -> np.ndarray:
    selected = list(values)
    if len(selected) != 6 or not all(isinstance(v, bool | np.bool_) for v in selected):
        raise ValueError(f"{name} must be 6 booleans (axes {', '.join(AXES)}), got {selected}")
    return np.array(selected, dtype=bool)


def wrench_at_point(placement: pin.SE3, wrench: np.ndarray, point: np.ndarray) -> np.ndarray:
    """A wrench [f; mu] given in a frame at its origin (`placement` = that frame's pose in the world)
    as the same wrench in world-aligned axes at `point` [m]: f_w = R f, mu_w = R mu + (p - point) x f_w
    (pinocchio's action of SE3 on a Force)."""
    in_world = placement.act(pin.Force(np.asarray(wrench, dtype=float)))
    return pin.SE3(np.eye(3), np.asarray(point, dtype=float)).actInv(in_world).vector


class AxisFilter(ABC):
    r"""Six independent linear systems x_i' = A_i x_i + B_i w_i (x_i = [e_i, z_i]), stepped exactly under ZOH.

    `output` gives (e, e', e'') per axis from the state and the held input: e = x_0,
    e' = C_v x + d_v w, e'' = C_a x + d_a w (the rows the subclasses define).
    """

    def __init__(self, a: np.ndarray, b: np.ndarray, dt: float, selected: np.ndarray) -> None:
        if not np.isfinite(dt) or dt <= 0.0:
            raise ValueError(f"the control period must be finite and > 0, got {dt}")
        self.dt = float(dt)
        self.selected = selected
        augmented = np.zeros((6, 3, 3))
        augmented[:, :2, :2], augmented[:, :2, 2] = a * dt, b * dt
        exponentials = np.array([scipy.linalg.expm(m) for m in augmented])
        # the six 2 x 2 Ad and 2-vectors Bd as (6,) columns: elementwise products beat einsum here
        (self._a00, self._a01), (self._a10, self._a11) = exponentials[:, 0, :2].T, exponentials[:, 1, :2].T
        self._b0, self._b1 = exponentials[:, 0, 2], exponentials[:, 1, 2]
        self._mask = selected.astype(float)
        self.reset()

    def step(self, w: np.ndarray) -> None:
        """x <- Ad x + Bd w over dt with w held; unselected axes see no input and stay at rest."""
        w = self._mask * w
        e, z = self.state
        self.state = (self._a00 * e + self._a01 * z + self._b0 * w, self._a10 * e + self._a11 * z + self._b1 * w)
        self.last_input = w
        self.held = False
        self.steps += 1

    def hold(self) -> None:
        """The stale-input stop: the offset held, its rate zero (the integral of the PI kept)."""
        self.last_input = np.zeros(6)
        self.held = True

    def reset(self) -> None:
        """Back to rest: no offset, no rate, no integral."""
        self.state = (np.zeros(6), np.zeros(6))  # (e, the second state), per axis
        self.last_input = np.zeros(6)
        self.held = False
        self.steps = 0  # taken with a fresh wrench since the last reset

    def offset(self) -> np.ndarray:
        """e per axis, in the task frame."""
        return self.state[0].copy()

    def rates(self) -> tuple[np.ndarray, np.ndarray]:
        """(e', e'') per axis at the state with the last input held; zero while held."""
        if self.held:
            return np.zeros(6), np.zeros(6)
        return self._rates()

    @abstractmethod
    def _rates(self) -> tuple[np.ndarray, np.ndarray]:
        """(e', e'') from the state and the last input."""


class Admittance(AxisFilter):
    r"""M e'' + D e' + K e = w per axis, D = 2 zeta sqrt(M K); the state [e, e'].

    Args:
        mass: M_i > 0 [kg, kg m^2]. damping_ratio: zeta_i >= 0. stiffness: K_i >= 0 [N/m, N m/rad].
        selected_axes: the axes the admittance acts on (the others keep e = 0).
        dt: the control period [s].
    """

    def __init__(
        self, mass: object, damping_ratio: object, stiffness: object, selected_axes: object, dt: float
    ) -> None:
        self.mass = _six("admittance.mass", mass, 1e-9)
        self.stiffness = _six("admittance.stiffness", stiffness)
        self.damping_ratio = _six("admittance.damping_ratio", damping_ratio)
        self.damping = 2.0 * self.damping_ratio * np.sqrt(self.mass * self.stiffness)
        a = np.zeros((6, 2, 2))
        a[:, 0, 1] = 1.0
        a[:, 1, 0], a[:, 1, 1] = -self.stiffness / self.mass, -self.damping / self.mass
        b = np.zeros((6, 2))
        b[:, 1] = 1.0 / self.mass
        super().__init__(a, b, dt, _selection("admittance.selected_axes", selected_axes))

    def hold(self) -> None:
        super().hold()
        self.state = (self.state[0], np.zeros(6))  # so that the offset does not move on when the wrench comes back

    def _rates(self) -> tuple[np.ndarray, np.ndarray]:
        e, velocity = self.state
        return velocity.copy(), (self.last_input - self.damping * velocity - self.stiffness * e) / self.mass

    def __repr__(self) -> str:
        return (
            f"Admittance(axes={[a for a, s in zip(AXES, self.selected, strict=True) if s]}, M={self.mass.tolist()}, "
            f"D={self.damping.tolist()}, K={self.stiffness.tolist()})"
        )


class ForcePI(AxisFilter):
    r"""e' = k_P w + k_I z, z' = w per force-controlled axis; the state [e, z].

    Anti-windup by conditional integration: on an axis where the step would take |e'| beyond
    v_max (free space, the force far from f_ref), z is not integrated and e moves at
    sat(k_P w + k_I z, v_max), so the loop reaches a contact at most at v_max and without an
    integral wound up on the way. Below v_max the step is the exact ZOH one.

    Args:
        proportional_gain: k_P,i >= 0 [m/s per N, rad/s per N m].
        integral_gain: k_I,i >= 0 [m/s per N s, rad/s per N m s].
        selected_axes: S, the force-controlled axes.
        dt: the control period [s].
        max_velocity: v_max,i > 0 [m/s, rad/s]; inf: no limit.
    """

    def __init__(
        self,
        proportional_gain: object,
        integral_gain: object,
        selected_axes: object,
        dt: float,
        max_velocity: object = (np.inf,) * 6,
    ) -> None:
        self.proportional_gain = _six("hybrid.proportional_gain", proportional_gain)
        self.integral_gain = _six("hybrid.integral_gain", integral_gain)
        self.max_velocity = np.asarray(max_velocity, dtype=float)
        if self.max_velocity.shape != (6,) or np.any(np.isnan(self.max_velocity)) or np.any(self.max_velocity <= 0):
            raise ValueError(f"hybrid.max_velocity must be 6 numbers > 0, got {np.asarray(max_velocity).tolist()}")
        selected = _selection("hybrid.selected_axes", selected_axes)
        if np.any(selected & (self.proportional_gain == 0.0) & (self.integral_gain == 0.0)):
            raise ValueError("hybrid: a force-controlled axis needs a proportional or an integral gain > 0")
        a = np.zeros((6, 2, 2))
        a[:, 0, 1] = self.integral_gain
        b = np.stack((self.proportional_gain, np.ones(6)), axis=1)
        super().__init__(a, b, dt, selected)

    def step(self, w: np.ndarray) -> None:
        e, z = self.state
        super().step(w)
        rate = self.proportional_gain * self.last_input + self.integral_gain * self.state[1]
        saturated = np.abs(rate) > self.max_velocity
        if np.any(saturated):
            frozen = self.proportional_gain * self.last_input + self.integral_gain * z
            limited = np.clip(frozen, -self.max_velocity, self.max_velocity)
            self.state = (
                np.where(saturated, e + limited * self.dt, self.state[0]),
                np.where(saturated, z, self.state[1]),
            )
        self.saturated = saturated

    def reset(self) -> None:
        super().reset()
        self.saturated = np.zeros(6, dtype=bool)

    def _rates(self) -> tuple[np.ndarray, np.ndarray]:
        w = self.last_input
        rate = self.proportional_gain * w + self.integral_gain * self.state[1]
        limited = np.clip(rate, -self.max_velocity, self.max_velocity)
        # e'' = k_P w' + k_I w: the measured wrench's derivative is left out (it is noise); 0 while limited
        return limited, np.where(self.saturated, 0.0, self.integral_gain * w)

    def __repr__(self) -> str:
        return (
            f"ForcePI(force axes={[a for a, s in zip(AXES, self.selected, strict=True) if s]}, "
            f"k_P={self.proportional_gain.tolist()}, k_I={self.integral_gain.tolist()}, "
            f"v_max={self.max_velocity.tolist()})"
        )


class ForceSample(NamedTuple):
    """What the force part used in one cycle, for diagnostics (world-aligned, at the end effector)."""

    measured: np.ndarray
    desired: np.ndarray
    offset: np.ndarray
    stale: bool


class ReferenceShaping:
    """Admittance or hybrid: the pose reference moved by the filter's offset in the task frame.

    Args:
        law: the Admittance or the ForcePI.
        end_effector: the frame id the force acts at and the pose task drives.
        control_frame: the task frame's id (its rotation at the current q gives R_t).
    """

    def __init__(self, law: AxisFilter, end_effector: int, control_frame: int) -> None:
        self.law = law
        self.end_effector = end_effector
        self.control_frame = control_frame

    def task_rotation(self, kinematics: Kinematics) -> np.ndarray:
        return kinematics.placement(self.control_frame).rotation

    def shape(
        self,
        kinematics: Kinematics,
        reference: PoseReference,
        measured: np.ndarray | None,
        desired: np.ndarray,
    ) -> tuple[PoseReference, ForceSample]:
        """The compliant reference for this cycle; `measured` None (no fresh sensor wrench) holds the filter.

        measured, desired: [f; mu] world-aligned at the end effector's origin.
        """
        rotation = np.zeros((6, 6))  # diag(R_t, R_t)
        rotation[:3, :3] = rotation[3:, 3:] = self.task_rotation(kinematics)
        stale = measured is None
        if stale:
            self.law.hold()
        else:
            self.law.step(rotation.T @ (measured - desired))
        velocity, acceleration = self.law.rates()
        e = self.law.offset()
        offset, velocity, acceleration = np.vstack((e, velocity, acceleration)) @ rotation.T
        shaped = PoseReference(
            reference.position + offset[:3],
            pin.exp3(offset[3:]) @ reference.rotation,
            reference.linear_velocity + velocity[:3],
            reference.angular_velocity + velocity[3:],
            reference.linear_acceleration + acceleration[:3],
            reference.angular_acceleration + acceleration[3:],
        )
        return shaped, ForceSample(np.zeros(6) if stale else measured, desired, e, stale)

    def reset(self) -> None:
        self.law.reset()

    def __repr__(self) -> str:
        return f"ReferenceShaping({self.law!r})"


class Impedance:
    r"""Impedance on the effort interface, K and D diagonal in the task frame (see the module).

    Without `mass`: tau = J^T (K x~ + D x~' - f_ref) + g(q), the robot's own inertia stays.
    With `mass` M_d (inertia shaping, operational space; Siciliano-Villani 9.3, Hogan 1985): with
    H the joint-space inertia, Lambda = (J H^-1 J^T)^-1 and the measured wrench f_m,

        F   = Lambda (xdd_d - Jdot qd) + Lambda M_d^-1 (D x~' + K x~ - f_ref) + (Lambda M_d^-1 - I) f_m,
        tau = J^T F + C(q, qd) qd + g(q) + D_q qd + F_c tanh(qd / v_eps),

    the last two the model's joint losses (RigidBodyDynamics.losses). Into H qdd + C qd + g + losses
    = tau + J^T f_m it gives xdd = J qdd + Jdot qd = xdd_d + M_d^-1 (D x~' + K x~ - f_ref + f_m): with
    e = x - x_d, M_d e'' + D e' + K e = f_m - f_ref, the admittance's model. M_d, D, K are diagonal in
    the task frame. Without a fresh sensor wrench f_m is taken as 0 (the apparent inertia is then Lambda).

    `force_loop` (a ReferenceShaping with a ForcePI, inertia shaping on) closes the notes' direct force
    control around the shaped impedance: along its axes the PI moves the reference until f_m = f_ref
    (the impedance is the inner motion loop), along the others the impedance holds the pose reference.

    Args:
        dynamics: the robot's rigid-body dynamics (pinocchio).
        end_effector: the frame id of the controlled point.
        control_frame: the task frame's id.
        stiffness: K_p per axis [N/m, N m/rad], >= 0. damping: K_d per axis [N s/m, N m s/rad], >= 0.
        mass: M_d per axis [kg, kg m^2], > 0; None: no inertia shaping.
        force_loop: the force-controlled axes' PI around the shaped impedance; None: none.
    """

    def __init__(
        self,
        dynamics: RigidBodyDynamics,
        end_effector: int,
        control_frame: int,
        stiffness: object,
        damping: object,
        mass: object | None = None,
        force_loop: ReferenceShaping | None = None,
    ) -> None:
        self.dynamics = dynamics
        self.end_effector = end_effector
        self.control_frame = control_frame
        self.stiffness = _six("impedance.stiffness", stiffness)
        self.damping = _six("impedance.damping", damping)
        self.mass = None if mass is None else _six("impedance.mass", mass, 1e-9)
        if force_loop is not None and self.mass is None:
            raise ValueError("impedance.force_axes needs inertia shaping (impedance.mass > 0)")
        self.force_loop = force_loop

    def _gain(self, rotation: np.ndarray, diagonal: np.ndarray) -> np.ndarray:
        gain = np.zeros((6, 6))
        gain[:3, :3] = rotation @ np.diag(diagonal[:3]) @ rotation.T
        gain[3:, 3:] = rotation @ np.diag(diagonal[3:]) @ rotation.T
        return gain

    def error(self, kinematics: Kinematics, reference: PoseReference, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """x~ = [s_d - s_e; log(R_d R_e^T)] and x~' = [v_d; omega_d] - J qd, world-aligned."""
        placement = kinematics.placement(self.end_effector)
        pose_error = np.concatenate(
            (reference.position - placement.translation, pin.log3(reference.rotation @ placement.rotation.T))
        )
        twist = np.concatenate((reference.linear_velocity, reference.angular_velocity))
        return pose_error, twist - kinematics.jacobian(self.end_effector) @ qd

    def torque(
        self,
        kinematics: Kinematics,
        reference: PoseReference,
        qd: np.ndarray,
        desired: np.ndarray,
        measured: np.ndarray | None = None,
    ) -> np.ndarray:
        """tau [N m] at the snapshot's q and the measured qd; desired f_ref and measured f_m (None: not fresh)
        world-aligned at the end effector (f_m is used with inertia shaping only)."""
        rotation = kinematics.placement(self.control_frame).rotation
        pose_error, rate_error = self.error(kinematics, reference, qd)
        wrench = self._gain(rotation, self.stiffness) @ pose_error + self._gain(rotation, self.damping) @ rate_error
        jacobian = kinematics.jacobian(self.end_effector)
        if self.mass is None:
            return jacobian.T @ (wrench - desired) + self.dynamics.gravity(kinematics.q)
        return self._shaped_torque(kinematics.q, qd, jacobian, rotation, reference, wrench - desired, measured)

    def _shaped_torque(
        self,
        q: np.ndarray,
        qd: np.ndarray,
        jacobian: np.ndarray,
        rotation: np.ndarray,
        reference: PoseReference,
        spring_damper: np.ndarray,
        measured: np.ndarray | None,
    ) -> np.ndarray:
        model, data = self.dynamics.model, self.dynamics.data
        pin.computeJointJacobiansTimeVariation(model, data, q, qd)
        pin.updateFramePlacements(model, data)
        jacobian_rate = pin.getFrameJacobianTimeVariation(model, data, self.end_effector, pin.LOCAL_WORLD_ALIGNED)
        inertia = self.dynamics.mass_matrix(q)
        task_inertia = np.linalg.inv(jacobian @ np.linalg.solve(inertia, jacobian.T))  # Lambda
        shaping = task_inertia @ np.linalg.inv(self._gain(rotation, self.mass))  # Lambda M_d^-1
        acceleration = np.concatenate((reference.linear_acceleration, reference.angular_acceleration))
        force = task_inertia @ (acceleration - jacobian_rate @ qd) + shaping @ spring_damper
        if measured is not None:
            force += shaping @ measured - measured
        return jacobian.T @ force + self.dynamics.nonlinear_effects(q, qd) + self.dynamics.losses(qd)

    def reset(self) -> None:
        """A new state stream: the force loop (if any) starts from rest."""
        if self.force_loop is not None:
            self.force_loop.reset()

    def __repr__(self) -> str:
        shaped = "" if self.mass is None else f", M_d={self.mass.tolist()}"
        loop = "" if self.force_loop is None else f", force loop {self.force_loop.law!r}"
        return f"Impedance(K_p={self.stiffness.tolist()}, K_d={self.damping.tolist()}{shaped}{loop})"
