"""geometry_msgs/WrenchStamped <-> [f; mu] (6,) [N, N m], for the force sensor and force references."""

from __future__ import annotations

import math

import numpy as np
from geometry_msgs.msg import WrenchStamped

from ros_adapters.messages import MessageRejected, time_msg


def wrench_vector(message: WrenchStamped) -> np.ndarray:
    """[f_x, f_y, f_z, mu_x, mu_y, mu_z] of the message, unchecked (checked_wrench checks it)."""
    force, torque = message.wrench.force, message.wrench.torque
    return np.array([force.x, force.y, force.z, torque.x, torque.y, torque.z])


def checked_wrench(vector: np.ndarray, limit: float) -> np.ndarray:
    """`vector` [f; mu] (6,) as it is; MessageRejected when a component is NaN, inf or beyond `limit`.

    Checked on Python floats: for six values numpy's per-call overhead is most of the cost."""
    values = vector.tolist()
    if not all(map(math.isfinite, values)):
        raise MessageRejected(f"the wrench has non-finite components {values}")
    largest = max(map(abs, values))
    if largest > limit:
        raise MessageRejected(f"a wrench component of {largest:.6g} is beyond max_wrench {limit:g}")
    return vector


def wrench_stamped(vector: np.ndarray, frame_id: str, stamp_ns: int) -> WrenchStamped:
    """The message of a [f; mu] vector in frame_id at stamp_ns."""
    message = WrenchStamped()
    message.header.frame_id = frame_id
    message.header.stamp = time_msg(stamp_ns)
    wrench = message.wrench
    wrench.force.x, wrench.force.y, wrench.force.z = (float(v) for v in vector[:3])
    wrench.torque.x, wrench.torque.y, wrench.torque.z = (float(v) for v in vector[3:])
    return message
