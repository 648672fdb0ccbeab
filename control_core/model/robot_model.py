"""The robot model the simulator and the controller share: a URDF loaded with pinocchio.

`RobotModel` is the robot, immutable after loading (pinocchio's `model`); `Kinematics` is
the scratch space of one cycle (pinocchio's `data`): it runs forward kinematics and the
joint Jacobians once per configuration q, and every task reads frame poses and Jacobians
from it, as Pink's `Configuration` does.

Conventions (the course notes, 000): the world frame is the model's root frame; the
geometric Jacobian of a frame is 6 x n with rows [v; omega], v the linear velocity of the
frame's origin and omega its angular velocity, both in world coordinates
(pinocchio's LOCAL_WORLD_ALIGNED).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from control_core.model import robots


class RobotModelError(ValueError):
    """A robot description that cannot be loaded or used, with the reason."""


class UnknownFrame(RobotModelError):
    """A frame name the model does not have."""


class RobotModel:
    """A fixed-base serial or tree robot with revolute and prismatic joints.

    Attributes:
        name: the URDF's robot name.
        urdf: the URDF text the model was built from (what `robot_description` publishes).
        joint_names: actuated joints, in pinocchio's order, which is the order of every
            joint vector of this package (joint_states, commands, q).
        lower, upper: position limits [rad or m].
        velocity_limit: [rad/s or m/s]. effort_limit: [N m or N].
        actuated: (n,) bool, the joints a motor drives. A joint whose URDF effort limit is 0
            (`<limit effort="0"/>`) is passive: no torque can be applied there (the acrobot's
            shoulder). passive_joints: the names of the others.
        initial_positions: the robot's own start configuration ("home" in its SRDF, else
            zero clipped into the limits).
        default_end_effector: the frame tasks act on when none is named: the last frame of
            the URDF.
        base_frame: the root link, in which every pose is expressed.
    """

    def __init__(self, urdf: str, srdf_path: Path | None = None) -> None:
        try:
            self.model: pin.Model = pin.buildModelFromXML(urdf)
        except (RuntimeError, ValueError) as error:
            raise RobotModelError(f"cannot parse the robot description: {error}") from error
        if self.model.nq != self.model.nv:
            raise RobotModelError(
                "only revolute and prismatic joints are supported (nq must equal nv), "
                f"this model has nq={self.model.nq}, nv={self.model.nv}"
            )
        if self.model.nq == 0:
            raise RobotModelError("the robot description has no movable joint")
        self.urdf = urdf
        self.name: str = self.model.name
        self.joint_names: list[str] = [self.model.names[i] for i in range(1, self.model.njoints)]
        self.lower = np.array(self.model.lowerPositionLimit, dtype=float)
        self.upper = np.array(self.model.upperPositionLimit, dtype=float)
        self.velocity_limit = np.array(self.model.velocityLimit, dtype=float)
        self.effort_limit = np.array(self.model.effortLimit, dtype=float)
        self.actuated = self.effort_limit > 0.0
        self.passive_joints: list[str] = [n for n, a in zip(self.joint_names, self.actuated, strict=True) if not a]
        if srdf_path is not None:
            pin.loadReferenceConfigurations(self.model, str(srdf_path), False)
        if "home" in self.model.referenceConfigurations:
            self.initial_positions = np.array(self.model.referenceConfigurations["home"])
        else:
            self.initial_positions = np.clip(np.zeros(self.nq), self.lower, self.upper)
        self.frame_names: list[str] = [frame.name for frame in self.model.frames]
        self.default_end_effector: str = self.frame_names[-1]
        #: The world frame: the URDF's root link (frame 0 is pinocchio's 'universe').
        self.base_frame: str = self.frame_names[1]

    @classmethod
    def from_file(cls, path: str | Path) -> RobotModel:
        """Load a URDF file; a `.srdf` beside it with the same stem adds named configurations."""
        path = Path(path)
        try:
            urdf = path.read_text()
        except OSError as error:
            raise RobotModelError(f"cannot read robot description file '{path}': {error}") from error
        srdf = path.with_suffix(".srdf")
        return cls(urdf, srdf if srdf.is_file() else None)

    @classmethod
    def shipped(cls, name: str) -> RobotModel:
        """One of the robots in config/robots, by name (e.g. 'kuka_kr5')."""
        return cls.from_file(robots.urdf_path(name))

    @property
    def nq(self) -> int:
        """Number of joints n."""
        return self.model.nq

    def frame_id(self, name: str) -> int:
        """The pinocchio id of a frame; `UnknownFrame` names the frames there are."""
        if not self.model.existFrame(name):
            raise UnknownFrame(
                f"robot '{self.name}' has no frame '{name}'; its frames are " + ", ".join(self.frame_names[1:])
            )
        return self.model.getFrameId(name)

    def __repr__(self) -> str:
        return f"RobotModel(name={self.name!r}, joints={self.joint_names})"


@dataclass(frozen=True)
class FramePose:
    """A frame's pose in the world: rotation R (columns x, y, z axes) and position s [m]."""

    rotation: np.ndarray
    position: np.ndarray


class Kinematics:
    """Forward kinematics and Jacobians of one robot at one configuration q.

    Call `update(q)` once per control cycle; `pose(frame)` and `jacobian(frame)` then read
    the results without recomputing (pinocchio: forwardKinematics, computeJointJacobians,
    updateFramePlacements, then getFrameJacobian per frame asked for).
    """

    def __init__(self, robot: RobotModel) -> None:
        self.robot = robot
        self._model = robot.model
        self._data = robot.model.createData()
        self._jacobians: dict[int, np.ndarray] = {}
        # oMf[i] is a reference into data, which each update overwrites in place: the
        # references are looked up once (a boost.python lookup costs a microsecond a call).
        self._frame_placements = self._data.oMf
        self._placements: dict[int, pin.SE3] = {}
        self.q = np.array(robot.initial_positions, dtype=float)
        self.update(self.q)

    def update(self, q: np.ndarray) -> None:
        """Compute the kinematics at q (n,)."""
        model, data = self._model, self._data
        self.q = np.array(q, dtype=float)
        pin.computeJointJacobians(model, data, self.q)  # also runs forward kinematics
        pin.updateFramePlacements(model, data)
        self._jacobians.clear()

    def placement(self, frame_id: int) -> pin.SE3:
        """The frame's pose as pinocchio's SE3 (rotation, translation), read without copying:
        it holds the values of the latest update."""
        placement = self._placements.get(frame_id)
        if placement is None:
            placement = self._placements[frame_id] = self._frame_placements[frame_id]
        return placement

    def pose(self, frame_id: int) -> FramePose:
        """The frame's pose H = [R s; 0 1] in world coordinates."""
        placement = self._data.oMf[frame_id]
        return FramePose(placement.rotation.copy(), placement.translation.copy())

    def jacobian(self, frame_id: int) -> np.ndarray:
        """The geometric Jacobian (6, n), rows [J_v; J_omega], world-aligned, at the frame origin."""
        jacobian = self._jacobians.get(frame_id)
        if jacobian is None:
            jacobian = pin.getFrameJacobian(self._model, self._data, frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            self._jacobians[frame_id] = jacobian
        return jacobian
