"""The per-step fast paths of robot_sim and the task publishers, against rclpy and the general codecs.

- `reference` (the pose publishers): MultiDOFPointsEncoder of ReferencePointValues gives, for
  generated samples, the bytes rclpy serializes for `reference_points_message` of the same
  samples (test_codecs.assert_wire_equal), with R_d repeating (the quaternion kept) and changing.
- The command topics (robot_sim): CommandArrayDecoder gives the values, or the very CodecError,
  that decode_float64_multi_array gives, for generated messages of any layout, every truncation
  and random bytes.
- /tf is built and sent only while something subscribes to it.
(decode_clock's one-unpack path is test_codecs' Clock case: both directions, truncations,
corrupt words, random bytes.)
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from rclpy.serialization import serialize_message
from std_msgs.msg import Float64MultiArray
from test_codecs import FLOAT64, TEXT, assert_wire_equal, float_arrays
from trajectory_msgs.msg import MultiDOFJointTrajectory

from control_core.references.pose_reference import PoseReference
from robot_sim.node import RobotSimNode
from ros_adapters.codecs import CodecError, Stamp, decode_float64_multi_array
from ros_adapters.codecs.float_array import CommandArrayDecoder
from ros_adapters.codecs.trajectories import MultiDOFPointsEncoder
from ros_adapters.messages import ReferencePointValues, reference_points_message

tf2_msgs = pytest.importorskip("tf2_msgs.msg", reason="tf2_msgs is built during set-up (interfaces/)")

VECTOR = st.lists(FLOAT64, min_size=3, max_size=3).map(np.array)
ROTATION = st.lists(st.floats(-4.0, 4.0), min_size=3, max_size=3).map(lambda rpy: pin.rpy.rpyToMatrix(np.array(rpy)))
STAMP_NS = st.integers(0, (2**31 - 1) * 10**9)


@st.composite
def sample_lists(draw: st.DrawFn) -> list[tuple[int, PoseReference]]:
    """(time_from_start [ns], sample) lists whose rotations come from a pool of two: repeated and changing."""
    rotations = draw(st.lists(ROTATION, min_size=1, max_size=2))
    return [
        (
            draw(STAMP_NS),
            PoseReference(draw(VECTOR), draw(st.sampled_from(rotations)), *(draw(VECTOR) for _ in range(4))),
        )
        for _ in range(draw(st.integers(0, 3)))
    ]


def test_reference_bytes_are_rclpys_for_the_message_of_the_same_samples() -> None:
    values = ReferencePointValues()  # one for every example: its kept quaternion must never leak into the next
    encoders: dict[tuple[str, str], MultiDOFPointsEncoder] = {}

    @settings(max_examples=50, deadline=None)
    @given(sample_lists(), STAMP_NS, TEXT, TEXT)
    def check(samples: list[tuple[int, PoseReference]], stamp_ns: int, frame_id: str, end_effector: str) -> None:
        encoder = encoders.setdefault(
            (frame_id, end_effector), MultiDOFPointsEncoder([end_effector] if end_effector else [], frame_id)
        )
        ours = encoder.encode(Stamp.from_ns(stamp_ns), [(values(s), Stamp.from_ns(t)) for t, s in samples])
        message = reference_points_message(samples, stamp_ns, frame_id, end_effector)
        assert_wire_equal(ours, serialize_message(message), MultiDOFJointTrajectory)

    check()


def test_a_point_that_is_not_nineteen_values_or_a_stamp_that_does_not_fit_is_refused_by_name() -> None:
    encoder = MultiDOFPointsEncoder([], "base_link")
    with pytest.raises(CodecError, match="a point of 144 bytes, not 19 float64"):
        encoder.encode(Stamp(0, 0), [(bytes(144), Stamp(0, 0))])
    with pytest.raises(CodecError, match=r"points.time_from_start \(2147483648, 0\) does not fit"):
        encoder.encode(Stamp(0, 0), [(bytes(152), Stamp(2**31, 0))])


def _data_or_error(decode, data: bytes) -> tuple[str, bytes | str]:
    try:
        return "values", np.asarray(decode(data)).tobytes()
    except CodecError as error:
        return "refused", str(error)


@settings(max_examples=200, deadline=None)
@given(float_arrays(), st.integers(0, 8), st.data())
def test_the_command_decoder_gives_what_the_general_decoder_gives(
    message: Float64MultiArray, length: int, data: st.DataObject
) -> None:
    """Any layout, any length, the decoder's own length or not; cut anywhere, or with bytes appended."""
    if data.draw(st.booleans()):
        message.layout.dim = []
        message.data = data.draw(st.lists(FLOAT64, min_size=length, max_size=length))
    encoded = serialize_message(message)
    cut = data.draw(st.integers(0, len(encoded) + 8))
    candidate = encoded[:cut] if cut <= len(encoded) else encoded + bytes(cut - len(encoded))
    decoder = CommandArrayDecoder(length)
    general = _data_or_error(lambda b: decode_float64_multi_array(b).data, candidate)
    assert _data_or_error(decoder.data, candidate) == general


@settings(max_examples=200, deadline=None)
@given(st.binary(max_size=120), st.integers(0, 8))
def test_random_bytes_give_the_command_decoder_what_they_give_the_general_one(data: bytes, length: int) -> None:
    general = _data_or_error(lambda b: decode_float64_multi_array(b).data, data)
    assert _data_or_error(CommandArrayDecoder(length).data, data) == general


def test_tf_is_built_only_while_something_subscribes(graph):
    sim = graph.add(RobotSimNode, mode="lockstep", lockstep_tf_rate=1e6)  # due with every state
    probe = graph.node("probe")
    commands = probe.create_publisher(Float64MultiArray, "velocity_commands", 10)
    graph.spin_until(lambda: commands.get_subscription_count() > 0, 10, "the sim's command subscription")
    built = []
    publish_tf = sim._publish_tf
    sim._publish_tf = lambda stamp: (built.append(stamp), publish_tf(stamp))
    for step in range(1, 4):
        commands.publish(Float64MultiArray(data=[0.1] * 6))
        graph.spin_until(lambda step=step: sim.sim.steps == step, 10, f"step {step}")
    assert built == [], "/tf was built with nobody subscribed"
    received = []
    probe.create_subscription(tf2_msgs.TFMessage, "/tf", received.append, 100)
    graph.spin_until(lambda: sim.tf.get_subscription_count() > 0, 10, "the /tf subscription matched")
    commands.publish(Float64MultiArray(data=[0.1] * 6))
    graph.spin_until(lambda: received, 10, "a /tf message once subscribed")
    assert built and received[-1].transforms[0].header.stamp in built  # the states once subscribed (resends too)
