"""CDR codecs for the messages that run every cycle: bytes in, numpy out, and back, with no message objects.

Raw subscriptions (`create_subscription(..., raw=True)`) hand the decoders the bytes that
were on the wire; a publisher publishes an encoder's bytes as they are (rclpy's
`Publisher.publish` takes `bytes`). What goes on the wire equals rclpy's own serialization
of the same message (test/test_codecs.py), so a user's own rclpy node sees no difference.
"""

from ros_adapters.codecs.cdr import CodecError, Stamp
from ros_adapters.codecs.clock import decode_clock, decode_clock_ns, encode_clock
from ros_adapters.codecs.float_array import (
    Dimension,
    Float64MultiArrayEncoder,
    Float64MultiArrayPublisher,
    Float64MultiArrayValues,
    decode_float64_multi_array,
)
from ros_adapters.codecs.joint_state import JointStateDecoder, JointStateEncoder, JointStateValues
from ros_adapters.codecs.trajectories import (
    JOINT,
    MULTI_DOF,
    JointPoint,
    MultiDOFPoint,
    TrajectoryDecoder,
    TrajectoryEncoder,
    TrajectoryLayout,
    TrajectoryValues,
)
from ros_adapters.codecs.wrench import WrenchStampedEncoder, WrenchStampedValues, decode_wrench_stamped

__all__ = [
    "JOINT",
    "MULTI_DOF",
    "CodecError",
    "Dimension",
    "Float64MultiArrayEncoder",
    "Float64MultiArrayPublisher",
    "Float64MultiArrayValues",
    "JointPoint",
    "JointStateDecoder",
    "JointStateEncoder",
    "JointStateValues",
    "MultiDOFPoint",
    "Stamp",
    "TrajectoryDecoder",
    "TrajectoryEncoder",
    "TrajectoryLayout",
    "TrajectoryValues",
    "WrenchStampedEncoder",
    "WrenchStampedValues",
    "decode_clock",
    "decode_clock_ns",
    "decode_float64_multi_array",
    "decode_wrench_stamped",
    "encode_clock",
]
