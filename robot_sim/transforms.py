"""The robot's link transforms as robot_state_publisher gives them, from the sim's own FK.

For every URDF joint, parent link -> child link: moving joints go on `/tf` at each state,
fixed ones once on `/tf_static`. Read from pinocchio's frames: a joint frame's parent frame
is its parent link, and the body frame whose parent is the joint frame is its child link.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import pinocchio as pin

from control_core.model.robot_model import RobotModel


class LinkPair(NamedTuple):
    parent: str
    child: str
    parent_id: int
    child_id: int


def link_pairs(robot: RobotModel) -> tuple[list[LinkPair], list[LinkPair]]:
    """(moving, fixed) parent -> child link pairs, one per URDF joint."""
    frames = robot.model.frames
    moving, fixed = [], []
    for joint_id, frame in enumerate(frames):
        if frame.type not in (pin.FrameType.JOINT, pin.FrameType.FIXED_JOINT) or joint_id == 0:
            continue
        children = [i for i, f in enumerate(frames) if f.type == pin.FrameType.BODY and f.parentFrame == joint_id]
        if not children:
            continue
        pair = LinkPair(frames[frame.parentFrame].name, frames[children[0]].name, frame.parentFrame, children[0])
        (moving if frame.type == pin.FrameType.JOINT else fixed).append(pair)
    return moving, fixed


def relative_placements(placements: Sequence[pin.SE3], pairs: list[LinkPair]) -> list[pin.SE3]:
    """parent^-1 child for each pair, from the frames' world placements (pinocchio's data.oMf)."""
    return [placements[p.parent_id].actInv(placements[p.child_id]) for p in pairs]
