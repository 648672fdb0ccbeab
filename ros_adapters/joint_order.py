"""Joint vectors from sensor_msgs/JointState in the model's joint order."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from sensor_msgs.msg import JointState

from control_core.metrics import all_finite
from ros_adapters.messages import MessageRejected, joint_indices


class JointOrder:
    """Maps a JointState's named positions onto the model's joint order.

    Joints the model does not have are ignored (a gripper, another arm); a model joint
    missing from the message is refused.
    """

    def __init__(self, joint_names: list[str]) -> None:
        self.joint_names = list(joint_names)
        self._cache: tuple[tuple[str, ...], np.ndarray] | None = None

    def positions(self, message: JointState) -> np.ndarray:
        return self.read(tuple(message.name), message.position, "positions")

    def velocities(self, message: JointState) -> np.ndarray:
        return self.read(tuple(message.name), message.velocity, "velocities")

    def read(self, names: tuple[str, ...], values: Sequence[float], what: str) -> np.ndarray:
        """The model's joints of `values`, one per name of the message (a JointState's, or the
        numbers ros_adapters.codecs decodes from its bytes); `what` names them in a refusal."""
        if len(values) != len(names):
            raise MessageRejected(f"joint_states has {len(names)} names and {len(values)} {what}")
        if self._cache is None or self._cache[0] != names:
            self._cache = (names, np.array(joint_indices(names, self.joint_names, "joint_states")))
        vector = np.asarray(values, dtype=float)[self._cache[1]]
        if not all_finite(vector.tolist()):
            raise MessageRejected(f"joint_states has non-finite {what}")
        return vector
