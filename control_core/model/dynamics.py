"""Rigid-body dynamics of the robot, the CMU notes' equations of motion (003), over pinocchio:

    H(q) qdd + C(q, qd) qd + G(q) = tau - D qd - F_c tanh(qd / v_eps)

H is the joint-space mass matrix [kg m^2], C(q, qd) qd the Coriolis and centrifugal torques
(the notes' vector C(theta, thetadot)), G(q) the gravity torques, tau the joint torques [N m];
q is the notes' theta. The right-hand side's last two terms are the joints' losses, which the
notes leave out: viscous damping D [N m s/rad] (URDF <dynamics damping>) and Coulomb friction
F_c [N m] (<dynamics friction>), each a diagonal given per joint.

Reflected rotor inertia (pinocchio's armature) is part of H: a motor turning N times faster
than its joint behind a gear of ratio N adds J_m N^2 to H's diagonal. URDF has no field for it;
this module reads Drake's extension (`<drake:rotor_inertia value="J_m"/>` and
`<drake:gear_ratio value="N"/>` in a <transmission>'s <actuator>); a robot without them has none.
"""

from __future__ import annotations

import xml.etree.ElementTree as ElementTree

import numpy as np
import pinocchio as pin

from control_core.model.robot_model import RobotModel

#: v_eps [rad/s]: below about this speed the Coulomb friction fades smoothly to zero.
DEFAULT_FRICTION_VELOCITY = 0.02

_DRAKE = "{http://drake.mit.edu}"


def reflected_rotor_inertia(urdf: str, joint_names: list[str]) -> np.ndarray:
    """J_m N^2 per joint [kg m^2] from the URDF's transmissions (Drake's extension); 0 where absent.

    The `drake` prefix must be declared on <robot> as xmlns:drake="http://drake.mit.edu".
    """
    armature = np.zeros(len(joint_names))
    index = {name: i for i, name in enumerate(joint_names)}
    try:
        root = ElementTree.fromstring(urdf)
    except ElementTree.ParseError as error:  # e.g. a drake: prefix without xmlns:drake on <robot>
        raise ValueError(f"cannot read the transmissions of the robot description: {error}") from error
    for transmission in root.iter("transmission"):
        joint, actuator = transmission.find("joint"), transmission.find("actuator")
        if joint is None or actuator is None or joint.get("name") not in index:
            continue
        rotor = actuator.find(f"{_DRAKE}rotor_inertia")
        ratio = actuator.find(f"{_DRAKE}gear_ratio")
        if rotor is None:
            continue
        gear_ratio = 1.0 if ratio is None else float(ratio.get("value", "1"))
        armature[index[joint.get("name")]] = float(rotor.get("value", "0")) * gear_ratio**2
    return armature


def mass_matrix(model: pin.Model, data: pin.Data, q: np.ndarray) -> np.ndarray:
    """H(q) (n, n) [kg m^2] of `model` (armature included), computed in `data` by pinocchio's crba.

    crba fills the upper triangle only; the lower one is mirrored from it. A fresh array.
    """
    upper = pin.crba(model, data, q)
    return np.triu(upper) + np.triu(upper, 1).T


class RigidBodyDynamics:
    """The equations of motion of one robot: forward and inverse dynamics and integration.

    The robot's pinocchio model is copied once (so the armature can be set on it without
    touching the shared `RobotModel`) and gets its own `data`, the scratch space every call
    reuses; each call runs one pinocchio algorithm and returns the fresh array it gives.

    Args:
        robot: the model; its URDF gives the inertias, D, F_c and the transmissions.
        substeps: sub-steps per `step` call (>= 1), each dt / substeps long.
        armature: reflected rotor inertia (n,) [kg m^2], >= 0; default from the URDF's
            transmissions (`reflected_rotor_inertia`). Zeros give the bare links.
        friction_velocity: v_eps [rad/s] > 0 of the smooth Coulomb friction, see `losses`.

    Attributes:
        model, data: pinocchio's (the copy with the armature, and its scratch space).
        damping: D (n,) [N m s/rad]. friction: F_c (n,) [N m]. armature: (n,) [kg m^2].
    """

    def __init__(
        self,
        robot: RobotModel,
        substeps: int = 10,
        armature: np.ndarray | None = None,
        friction_velocity: float = DEFAULT_FRICTION_VELOCITY,
    ) -> None:
        if isinstance(substeps, bool) or not isinstance(substeps, int | np.integer) or substeps < 1:
            raise ValueError(f"substeps must be an integer >= 1, got {substeps!r}")
        if not np.isfinite(friction_velocity) or friction_velocity <= 0.0:
            raise ValueError(f"friction_velocity must be finite and > 0, got {friction_velocity}")
        self.robot = robot
        self.n = robot.nq
        self.substeps = int(substeps)
        self.friction_velocity = float(friction_velocity)
        if armature is None:
            armature = reflected_rotor_inertia(robot.urdf, robot.joint_names)
        armature = np.array(armature, dtype=float)
        if armature.shape != (self.n,) or not np.all(np.isfinite(armature)) or np.any(armature < 0.0):
            raise ValueError(f"armature must be {self.n} finite values >= 0, got {armature.tolist()}")
        self.model: pin.Model = robot.model.copy()
        self.model.armature = armature
        self.data: pin.Data = self.model.createData()
        self.armature = armature
        self.damping = np.array(self.model.damping, dtype=float)
        self.friction = np.array(self.model.friction, dtype=float)

    def losses(self, qd: np.ndarray) -> np.ndarray:
        """D qd + F_c tanh(qd / v_eps) [N m]: the torques the joints lose to damping and friction.

        Coulomb friction is F_c sign(qd). The sign is smoothed to tanh(qd / v_eps) because the
        discontinuous sign makes the equations of motion stiff at rest: an explicit step
        overshoots qd = 0, the friction flips and the joint chatters around zero velocity.
        tanh has the slope F_c / v_eps at qd = 0, a viscous damping that a sub-step h meets
        stably while h lambda_max(H^-1 F_c / v_eps) < 2; with v_eps = 0.02 rad/s (about 1 deg/s;
        above 3 v_eps, tanh is within 0.5 % of the sign), the KR5's figures and h = 1 ms (dt = 0.01 s
        in 10 sub-steps) it is at most 0.5.
        The price: no stiction, so a joint at rest under a small torque creeps at about
        v_eps tau / F_c instead of sticking.
        """
        return self.damping * qd + self.friction * np.tanh(qd / self.friction_velocity)

    def acceleration(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """qdd = H(q)^-1 (tau - D qd - F_c tanh(qd / v_eps) - C(q, qd) qd - G(q)) [rad/s^2].

        Forward dynamics by the articulated-body algorithm (pinocchio's aba), O(n), without
        forming or inverting H.
        """
        return pin.aba(self.model, self.data, q, qd, tau - self.losses(qd))

    def step(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """(q, qd) after dt [s] with tau held constant: `substeps` semi-implicit Euler sub-steps.

        Each sub-step of h = dt / substeps: qd <- qd + h qdd(q, qd, tau), then q <- q + h qd
        (the new velocity: symplectic Euler, whose energy error stays bounded, O(h), over long
        free motions instead of drifting as explicit Euler's does). q + h qd is the integration
        on the configuration space because every joint is revolute or prismatic (nq = nv).
        """
        if not np.isfinite(dt) or dt <= 0.0:
            raise ValueError(f"dt must be finite and > 0, got {dt}")
        h = dt / self.substeps
        q = np.array(q, dtype=float)
        qd = np.array(qd, dtype=float)
        tau = np.asarray(tau, dtype=float)
        for _ in range(self.substeps):
            q, qd = self.substep(q, qd, tau, h)
        return q, qd

    def substep(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
        """One semi-implicit Euler sub-step of h [s]: qd <- qd + h qdd(q, qd, tau), then q <- q + h qd.

        For callers whose torque changes at every sub-step (a drive sampled at the sub-step
        rate); `step` holds tau over dt.
        """
        qd = qd + h * self.acceleration(q, qd, tau)
        return q + h * qd, qd

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """H(q) (n, n) [kg m^2], symmetric positive definite, armature included (pinocchio's crba).

        crba fills the upper triangle only; the lower one is mirrored from it.
        """
        return mass_matrix(self.model, self.data, q)

    def nonlinear_effects(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """C(q, qd) qd + G(q) [N m] (pinocchio's nonLinearEffects: rnea with qdd = 0)."""
        return pin.nonLinearEffects(self.model, self.data, q, qd)

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """G(q) [N m], the torques that hold the robot still at q (computeGeneralizedGravity)."""
        return pin.computeGeneralizedGravity(self.model, self.data, q)

    def inverse_dynamics(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """tau = H(q) qdd + C(q, qd) qd + G(q) [N m] (rnea), without the losses D qd + friction."""
        return pin.rnea(self.model, self.data, q, qd, qdd)

    def energy(self, q: np.ndarray, qd: np.ndarray) -> float:
        """Total energy T + U [J]: T = qd^T H(q) qd / 2 (with the rotors), U = -sum m_i g . c_i(q)."""
        kinetic = 0.5 * float(qd @ self.mass_matrix(q) @ qd)
        return kinetic + float(pin.computePotentialEnergy(self.model, self.data, q))

    def __repr__(self) -> str:
        return (
            f"RigidBodyDynamics(robot={self.robot.name!r}, substeps={self.substeps}, "
            f"damping={self.damping.tolist()}, friction={self.friction.tolist()}, armature={self.armature.tolist()})"
        )
