"""What the environment does to the robot: compliant contact with the world, a user's push, and
what a wrist force/torque sensor feels of them (notes 001: tau = J^T gamma, the wrist sensor).

Contact. The robot's collision geometry (its URDF's <collision> elements) against the world's
objects (control_core.world), with pinocchio's geometry model and coal: for each pair
(robot body, object) coal gives the signed distance s (negative when they overlap: then -s is
the penetration depth, by GJK/EPA), the unit normal and a witness point on each body. With n the
unit normal from the object into the robot, d = -s >= 0 the penetration, p the contact point
(midway between the witness points) and v_p the velocity of the robot's point at p,

    d' = -n . v_p                                          penetration rate [m/s]
    f_n = max(0, k d + c d')                               compliant normal force [N], never pulling
    v_t = v_p - (n . v_p) n                                slip velocity [m/s]
    f_t = -mu f_n tanh(|v_t| / v_s) v_t / |v_t|            regularized Coulomb friction, |f_t| < mu f_n
    f = f_n n + f_t                                        the force on the robot at p [N, world axes]

with the object's stiffness k [N/m], damping c [N s/m] and friction coefficient mu (the world
file's). tanh smooths the sign of the slip as the joints' friction does (control_core.model.
dynamics): its slope mu f_n / v_s at zero slip is a viscous damping; v_s trades how well the
contact sticks (a tool at rest under a tangential push F < mu f_n creeps at about
v_s atanh(F / (mu f_n))) against the sub-step it needs to stay stable.

Joint torques, by the kineto-static duality: a force f at the point p of the body on joint j
acts on the joints as tau = J_p(q)^T f, J_p the point's linear Jacobian; computed as the wrench
F = [f; p x f] about the world origin, in world axes, through the joint's Jacobian J_j (6, n) in
pinocchio's WORLD convention (its twist [v; omega], v the velocity of the body's point at the
world origin: v_p = v + omega x p): tau = J_j^T F (getJointJacobian, WORLD; this needs no joint
origin o_j, equal to the world-aligned [f; (p - o_j) x f] at o_j).

A push (`ExternalWrench`): force f_E and torque m_E expressed in the axes of a frame E of the
model, applied at the end-effector frame's origin: in world axes f = R_E f_E, m = R_E m_E, and
tau = J_ee^T [f; m] with J_ee the end effector's world-aligned frame Jacobian.

The wrist sensor at frame S (origin o_S, rotation R_S) measures what acts on the bodies beyond
it (the geometry attached to S or to a frame below S in the frame tree, and the push when the end
effector is S or below it), expressed in S and taken about o_S:

    f_S = R_S^T sum f,     m_S = R_S^T sum (m + (p - o_S) x f)

The robot's own tool inertia is not part of the reading (the shipped tools are massless).

Which pairs to test (the broad phase). A dynamics sub-step needs tau_env at a new q, and most pairs
are far apart and stay so. `evaluate` at q_0 takes every pair's signed distance s_i(q_0) from coal
and anchors there. As q goes from q_0 along the segment to q, a point p of the robot geometry g of
pair i moves by at most

    |p(q) - p(q_0)| <= sum_k |q_k - q_0k| max |dp/dq_k| <= L (r_g + pi_g L),   L = ||q - q_0||_1

since |dp/dq_k| = |omega_k x (p - o_k)| <= |p - o_k| for a revolute joint k that moves g, and 1 for
a prismatic one; |p - o_k| <= a_g + P_g |q|: the joint placements' lengths from k out to g's joint,
g's bounding sphere about that joint's origin, and |q_m| of the prismatic joints m between (P_g
their 0/1 row). So r_g = max(unit_g, a_g + P_g |q_0|), unit_g = 1 when a prismatic joint moves g,
and pi_g = 1 when P_g is not zero (those |q_m| grow by at most L). A distance between sets changes
no more than their points move: s_i(q) >= s_i(q_0) - L (r_g + pi_g L), so pair i cannot touch
before L reaches L*_i, where L (r_g + pi_g L) = s_i(q_0) - SCREEN_MARGIN (the margin covers coal's
tolerances), and `joint_torques` asks coal only about the pairs with L >= L*_i. The bound holds for
any q, however the robot got there: a q far from the anchor only tests more pairs.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from control_core.model.robot_model import RobotModel
from control_core.world.description import World
from control_core.world.geometry import WORLD_PREFIX, add_world

#: v_s [m/s]: below about this slip speed the friction fades smoothly to zero.
DEFAULT_SLIP_VELOCITY = 0.01
#: [m]: a pair closer than this at the broad phase's anchor is measured at every call until the next
#: anchor, as one that overlaps there (coal's GJK/EPA tolerances are 1e-6 m and below).
SCREEN_MARGIN = 1e-4

_WORLD_ALIGNED, _WORLD = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED, pin.ReferenceFrame.WORLD


@dataclass(frozen=True)
class ContactPoint:
    """One robot body touching one world object.

    Attributes:
        robot_geometry: the robot's collision geometry (pinocchio's name, e.g. 'tool0_0').
        world_object: the object's name in the world file.
        point: p (3,) [m], world frame: midway between the two witness points.
        normal: n (3,), unit, from the object into the robot (the direction f_n pushes it).
        depth: d >= 0 [m], the penetration. depth_rate: d' [m/s].
        force: f (3,) [N], world axes: what the object exerts on the robot at p.
        sensed: whether the body is beyond the wrist sensor (its force is in the reading).
    """

    robot_geometry: str
    world_object: str
    point: np.ndarray
    normal: np.ndarray
    depth: float
    depth_rate: float
    force: np.ndarray
    sensed: bool


@dataclass(frozen=True)
class ExternalWrench:
    """A push on the end effector: force [N] and torque [N m] in the axes of `frame` (a frame id)."""

    frame: int
    force: np.ndarray
    torque: np.ndarray


@dataclass(frozen=True)
class Interaction:
    """The environment's action on the robot at one state.

    Attributes:
        contacts: the touching pairs.
        joint_torques: tau_env (n,) [N m or N], the contacts' and the push's J^T f.
        sensor_wrench: (6,) [f_S; m_S] [N, N m] in the sensor frame about its origin (zeros
            without a sensor).
    """

    contacts: tuple[ContactPoint, ...]
    joint_torques: np.ndarray
    sensor_wrench: np.ndarray

    @property
    def max_penetration(self) -> float:
        """The deepest penetration [m] (0 with no contact)."""
        return max((contact.depth for contact in self.contacts), default=0.0)


def normal_force(stiffness: float, damping: float, depth: float, depth_rate: float) -> float:
    """f_n = max(0, k d + c d') [N]: a spring-damper on the penetration that never pulls."""
    return max(0.0, stiffness * depth + damping * depth_rate)


def friction_force(friction: float, normal: float, slip: np.ndarray, slip_velocity: float) -> np.ndarray:
    """f_t = -mu f_n tanh(|v_t| / v_s) v_t / |v_t| [N]; zero at zero slip."""
    speed = float(np.linalg.norm(slip))
    if speed == 0.0 or normal == 0.0:
        return np.zeros(3)
    return (-friction * normal * math.tanh(speed / slip_velocity) / speed) * slip


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b of two 3-vectors (numpy's cross costs about ten times more on them)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _beyond(model: pin.Model, frame: int, ancestor: int) -> bool:
    """Whether `frame` is `ancestor` or below it in the model's frame tree."""
    while True:
        if frame == ancestor:
            return True
        if frame == 0:
            return False
        frame = model.frames[frame].parentFrame


def _lever_bounds(
    model: pin.Model, geometry_model: pin.GeometryModel, robot_ids: list[int]
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The broad phase's constants of each robot geometry g (module docstring, "Which pairs to
    test"): a_g and the 0/1 row P_g (the prismatic joints between a revolute joint and g) of the
    lever bound a_g + P_g |q|, unit_g (1 when a prismatic joint moves g) and pi_g (P_g not zero).
    Every joint is revolute or prismatic, one coordinate each (RobotModel refuses the others)."""
    prismatic_joints = {j for j in range(1, model.njoints) if model.joints[j].shortname().startswith("JointModelP")}
    size = len(robot_ids)
    static, prismatic, unit = np.zeros(size), np.zeros((size, model.nv)), np.zeros(size)
    for row, geometry_id in enumerate(robot_ids):
        body = geometry_model.geometryObjects[geometry_id]
        shape = body.geometry
        shape.computeLocalAABB()
        centre = body.placement.translation + body.placement.rotation @ shape.aabb_center
        length = float(np.linalg.norm(centre)) + float(shape.aabb_radius)  # max |x| over g, in joint j's frame
        between: list[int] = []  # the prismatic joints k in (i, j] of the joint i reached
        joint = body.parentJoint
        while joint > 0:  # from j to the root: `length` bounds |p - o_i| at joint i, less the |q_k|
            if joint in prismatic_joints:
                unit[row] = 1.0
                between.append(model.joints[joint].idx_v)
            else:
                static[row] = max(static[row], length)
                prismatic[row, between] = 1.0
            length += float(np.linalg.norm(model.jointPlacements[joint].translation))
            joint = model.parents[joint]
    # a geometry of no extent on a joint's axis would have no lever: the smallest positive one instead
    # (a larger bound is still a bound), so L* = s / r is finite
    return np.maximum(static, np.finfo(float).tiny), prismatic, unit, prismatic.any(axis=1)


class ContactModel:
    """Contact forces of one robot in one world, the push on its end effector, and the wrist sensor.

    Args:
        robot: the model; its URDF's <collision> elements are the geometry that touches.
        world: the objects (their stiffness, damping, friction).
        end_effector_frame: where an `ExternalWrench` is applied.
        sensor_frame: the wrist sensor's frame, or None for no sensor.
        slip_velocity: v_s [m/s] > 0 of the regularized friction.

    Two evaluations, on the model's own data, after the Jacobians (computeJointJacobians, which
    runs the forward kinematics) and the geometry placements:
    - `evaluate(q, qd, push)`: the whole `Interaction` (contacts, tau_env, the sensor's wrench).
      It anchors the broad phase (module docstring, "Which pairs to test") at q from every pair's
      signed distance (coal's computeDistances) the first time and whenever the broad phase can
      no longer rule out a pair that was apart at its anchor; otherwise it measures its candidates.
    - `joint_torques(q, qd, push)`: tau_env alone (None when nothing acts), what a dynamics
      sub-step needs: coal's signed distance of the broad phase's candidates only, and no
      pinocchio call at all when there are none and no push.
    Both give the same tau_env at the same state.
    """

    def __init__(
        self,
        robot: RobotModel,
        world: World,
        end_effector_frame: str,
        sensor_frame: str | None = None,
        slip_velocity: float = DEFAULT_SLIP_VELOCITY,
    ) -> None:
        if not (math.isfinite(slip_velocity) and slip_velocity > 0.0):
            raise ValueError(f"the slip velocity must be finite and > 0 m/s, got {slip_velocity}")
        self.robot, self.world, self.slip_velocity = robot, world, float(slip_velocity)
        model = robot.model
        self.end_effector = robot.frame_id(end_effector_frame)
        self.sensor = None if sensor_frame is None else robot.frame_id(sensor_frame)
        geometry_model = pin.GeometryModel()
        if world.objects:  # an empty world needs no collision geometry (nor the meshes it may name)
            try:
                geometry_model = pin.buildGeomFromUrdfString(model, robot.urdf, pin.GeometryType.COLLISION)
            except (RuntimeError, ValueError) as error:
                reason = " ".join(str(error).split())
                raise ValueError(f"cannot build the collision geometry of '{robot.name}': {reason}") from error
        robot_ids = [i for i, g in enumerate(geometry_model.geometryObjects) if g.parentJoint > 0]
        world_ids = add_world(world, geometry_model)
        self._pairs: list[tuple[int, str, str, float, float, float, bool]] = []
        pair_bodies = []  # the row of each pair's robot geometry in `robot_ids`
        for row, robot_id in enumerate(robot_ids):
            body = geometry_model.geometryObjects[robot_id]
            sensed = self.sensor is not None and _beyond(model, body.parentFrame, self.sensor)
            for world_id, item in zip(world_ids, world.objects, strict=True):
                geometry_model.addCollisionPair(pin.CollisionPair(robot_id, world_id))
                contact = item.contact
                self._pairs.append(
                    (
                        body.parentJoint,
                        body.name,
                        item.name,
                        contact.stiffness,
                        contact.damping,
                        contact.friction,
                        sensed,
                    )
                )
                pair_bodies.append(row)
        self.geometry_model = geometry_model
        self.push_sensed = self.sensor is not None and _beyond(model, self.end_effector, self.sensor)
        self._data = model.createData()
        self._geometry_data = pin.GeometryData(geometry_model)
        self._idle = Interaction((), np.zeros(model.nv), np.zeros(6))  # nothing to touch, no push
        self._levers = tuple(array[pair_bodies] for array in _lever_bounds(model, geometry_model, robot_ids))
        everything = list(range(len(self._pairs)))
        #: The broad phase's anchor q_0, and each pair's L*_i (ascending, the pairs in that order):
        #: pair i can touch at q only once ||q - q_0||_1 >= L*_i. No anchor: every pair is tested.
        self._anchor: np.ndarray | None = None
        self._thresholds: list[float] = [-math.inf] * len(everything)
        self._order: list[int] = everything
        #: The pairs that overlapped at the anchor (L*_i = -inf), and the first finite L*_i.
        self._settled: list[int] = []
        self._first_apart = math.inf

    @property
    def has_pairs(self) -> bool:
        """Whether any robot geometry can touch any object (False in an empty world)."""
        return bool(self._pairs)

    @property
    def idle(self) -> Interaction:
        """The interaction when nothing touches and nothing pushes."""
        return self._idle

    @property
    def world_geometry_names(self) -> list[str]:
        return [g.name.removeprefix(WORLD_PREFIX) for g in self.geometry_model.geometryObjects if g.parentJoint == 0]

    def candidates(self, q: np.ndarray) -> list[int]:
        """The pairs (ascending indices) the broad phase cannot rule out at q: those with
        ||q - q_0||_1 >= L*_i (module docstring); every pair before the broad phase has an anchor."""
        return list(self._order if self._anchor is None else self._near(q)[0])

    def _near(self, q: np.ndarray) -> tuple[list[int], bool]:
        """`candidates(q)` with an anchor, and whether they are only the pairs that overlapped at it."""
        reach = sum(map(abs, (q - self._anchor).tolist()))  # ||q - q_0||_1, on floats (a third of numpy's cost)
        if reach < self._first_apart:
            return self._settled, True
        return sorted(self._order[: bisect.bisect_right(self._thresholds, reach)]), False

    def evaluate(self, q: np.ndarray, qd: np.ndarray, push: ExternalWrench | None = None) -> Interaction:
        """The contacts, tau_env and the sensor's wrench at (q, qd) with the push (module docstring).

        The broad phase is anchored again at q (every pair's signed distance) whenever it cannot
        rule out a pair that was apart at its anchor; otherwise only its candidates are measured."""
        if push is None and not self._pairs:
            return self._idle
        model, data = self.robot.model, self._data
        pin.computeJointJacobians(model, data, q)  # the forward kinematics, and the Jacobians
        touching = []
        if self._pairs:
            pin.updateGeometryPlacements(model, data, self.geometry_model, self._geometry_data)
            pairs, settled = (None, False) if self._anchor is None else self._near(q)
            touching = self._touching(pairs) if settled else self._screen(q)
        if not touching and push is None:
            return self._idle
        torques = np.zeros(model.nv)
        sensed = [0.0] * 6  # what the sensor feels: the sum of [f; m + p x f] about the world origin
        contacts: list[ContactPoint] = []
        for index, result in touching:
            pair = self._pairs[index]
            jacobian = pin.getJointJacobian(model, data, pair[0], _WORLD)
            px, py, pz, nx, ny, nz, depth, depth_rate, wrench = self._contact(pair, result, jacobian.dot(qd).tolist())
            point, normal, force = np.array([px, py, pz]), np.array([nx, ny, nz]), np.array(wrench[:3])
            contacts.append(ContactPoint(pair[1], pair[2], point, normal, depth, depth_rate, force, pair[6]))
            torques += np.dot(wrench, jacobian)  # J^T F (np.dot: a third of the cost of @ on these sizes)
            if pair[6]:
                sensed = [total + part for total, part in zip(sensed, wrench, strict=True)]
        if push is not None:
            force, torque, end_effector = self._push(push, torques)
            if self.push_sensed:
                wrench = force.tolist() + (torque + _cross(end_effector, force)).tolist()
                sensed = [total + part for total, part in zip(sensed, wrench, strict=True)]
        if self.sensor is None:
            sensor_wrench = np.zeros(6)
        else:
            # the SE3 updateFramePlacement returns (reading data.oMf copies the frames' vector); about
            # o_S the moment is m - o_S x f, and [R^T f; R^T m_S] is the rows [f, m_S] times R
            sensor = pin.updateFramePlacement(model, data, self.sensor)
            fx, fy, fz, mx, my, mz = sensed
            ox, oy, oz = sensor.translation.tolist()
            moment = [mx - (oy * fz - oz * fy), my - (oz * fx - ox * fz), mz - (ox * fy - oy * fx)]
            sensor_wrench = np.dot([[fx, fy, fz], moment], sensor.rotation).ravel()
        return Interaction(tuple(contacts), torques, sensor_wrench)

    def joint_torques(self, q: np.ndarray, qd: np.ndarray, push: ExternalWrench | None = None) -> np.ndarray | None:
        """tau_env (n,) at (q, qd) with the push, as `evaluate` gives it, or None when nothing acts:
        coal's signed distance only for the broad phase's `candidates(q)`, no pinocchio call at all
        when there are none and no push. The anchor stays where `evaluate` put it."""
        pairs = self._order if self._anchor is None else self._near(q)[0]  # no pairs: no anchor, no order
        if not pairs and push is None:
            return None
        model, data = self.robot.model, self._data
        pin.computeJointJacobians(model, data, q)
        torques = None
        if pairs:
            geometry_model, geometry_data = self.geometry_model, self._geometry_data
            pin.updateGeometryPlacements(model, data, geometry_model, geometry_data)
            for index in pairs:  # `_touching`, inline: this runs at every sub-step
                result = pin.computeDistance(geometry_model, geometry_data, index)
                if result.min_distance < 0.0:
                    pair = self._pairs[index]
                    jacobian = pin.getJointJacobian(model, data, pair[0], _WORLD)
                    torque = np.dot(self._contact(pair, result, jacobian.dot(qd).tolist())[-1], jacobian)
                    torques = torque if torques is None else torques + torque
        if push is not None:
            if torques is None:
                torques = np.zeros(model.nv)
            self._push(push, torques)
        return torques

    def _touching(self, pairs: list[int]) -> list[tuple[int, object]]:
        """(index, coal's distance result) of the pairs among `pairs` that overlap (after the
        geometry placements)."""
        geometry_model, geometry_data = self.geometry_model, self._geometry_data
        touching = []
        for index in pairs:
            result = pin.computeDistance(geometry_model, geometry_data, index)
            if result.min_distance < 0.0:
                touching.append((index, result))
        return touching

    def _screen(self, q: np.ndarray) -> list[tuple[int, object]]:
        """Anchor the broad phase at q_0 = q (after the geometry placements) from every pair's signed
        distance s_i(q_0): L*_i, the smallest L with L (r_i + pi_i L) >= s_i - SCREEN_MARGIN (module
        docstring); the pairs that overlap, as `_touching` gives them."""
        geometry_data = self._geometry_data
        pin.computeDistances(self.geometry_model, geometry_data)
        results = geometry_data.distanceResults
        distances = [result.min_distance for result in results]
        static, prismatic, unit, quadratic = self._levers
        lever = np.maximum(static + prismatic @ np.abs(q), unit)  # > 0: _lever_bounds keeps it so
        gap = np.array(distances) - SCREEN_MARGIN
        growing = 0.5 * (np.sqrt(lever * lever + 4.0 * np.maximum(gap, 0.0)) - lever)
        thresholds = np.where(gap <= 0.0, -math.inf, np.where(quadratic, growing, gap / lever))
        order = np.argsort(thresholds, kind="stable")
        self._anchor = np.array(q, dtype=float)
        self._thresholds, self._order = thresholds[order].tolist(), order.tolist()
        overlapped = int(np.count_nonzero(gap <= 0.0))
        self._settled = sorted(self._order[:overlapped])
        self._first_apart = self._thresholds[overlapped] if overlapped < len(self._thresholds) else math.inf
        return [(index, results[index]) for index, distance in enumerate(distances) if distance < 0.0]

    def _push(self, push: ExternalWrench, torques: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Add the push's J_ee^T [f; m] to `torques` (after computeJointJacobians); f, m in world
        axes and the end effector's origin."""
        model, data = self.robot.model, self._data
        rotation = pin.updateFramePlacement(model, data, push.frame).rotation
        force, torque = rotation @ push.force, rotation @ push.torque
        end_effector = pin.updateFramePlacement(model, data, self.end_effector).translation
        jacobian = pin.getFrameJacobian(model, data, self.end_effector, _WORLD_ALIGNED)
        torques += jacobian.T @ np.concatenate([force, torque])
        return force, torque, end_effector

    def _contact(self, pair: tuple, result: object, twist: list[float]) -> tuple:
        """One touching pair, its body moving with `twist` [v; omega] (pinocchio's WORLD convention:
        v the velocity of the body's point at the world origin, world axes): the contact point p
        (px, py, pz), the normal n (nx, ny, nz), d, d' and the wrench [f; p x f] about the world
        origin (a list).

        The arithmetic is on Python floats: on 3-vectors it costs a tenth of numpy's per operation,
        and this runs at every sub-step of a press (the module docstring's formulas, unchanged)."""
        _, _, _, stiffness, damping, friction, _ = pair
        nx, ny, nz = result.normal.tolist()
        nx, ny, nz = -nx, -ny, -nz  # coal's normal points from the robot body into the object
        a, b = result.getNearestPoint1().tolist(), result.getNearestPoint2().tolist()
        px, py, pz = 0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1]), 0.5 * (a[2] + b[2])
        vx, vy, vz, wx, wy, wz = twist
        vx, vy, vz = vx + (wy * pz - wz * py), vy + (wz * px - wx * pz), vz + (wx * py - wy * px)  # v + omega x p
        normal_speed = nx * vx + ny * vy + nz * vz
        depth, depth_rate = -float(result.min_distance), -normal_speed
        pushing = normal_force(stiffness, damping, depth, depth_rate)
        fx, fy, fz = pushing * nx, pushing * ny, pushing * nz
        tx, ty, tz = vx - normal_speed * nx, vy - normal_speed * ny, vz - normal_speed * nz  # the slip v_t
        speed = math.sqrt(tx * tx + ty * ty + tz * tz)
        if speed != 0.0 and pushing != 0.0:  # friction_force, on floats
            ratio = -friction * pushing * math.tanh(speed / self.slip_velocity) / speed
            fx, fy, fz = fx + ratio * tx, fy + ratio * ty, fz + ratio * tz
        wrench = [fx, fy, fz, py * fz - pz * fy, pz * fx - px * fz, px * fy - py * fx]
        return px, py, pz, nx, ny, nz, depth, depth_rate, wrench
