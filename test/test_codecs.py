"""The CDR codecs against rclpy's own serialization, in both directions, with generated messages.

The truth is rclpy: `serialize_message` / `deserialize_message` and, in a graph, the bytes a
raw subscription takes from an ordinary publisher. rclpy's bytes are not canonical in two
places, measured here: it leaves alignment padding as it was in its buffer (stale bytes of
earlier messages reach the wire), and `serialize_message` returns the estimated size, which
can run past the content. So "byte for byte" means: our bytes are as long as the content
(rclpy reads them, and cannot read them one byte shorter) and equal rclpy's at every byte
whose value rclpy reads; where they differ, ours are zero and rclpy, reading its own bytes
with that byte flipped, gives the same message (the byte is padding by rclpy's own account).
"""

from __future__ import annotations

import array
import re
import struct
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np
import pytest
from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import Quaternion, Transform, Twist, Vector3, Wrench, WrenchStamped
from graph import Graph
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension
from trajectory_msgs.msg import (
    JointTrajectory,
    JointTrajectoryPoint,
    MultiDOFJointTrajectory,
    MultiDOFJointTrajectoryPoint,
)

from ros_adapters.codecs import (
    JOINT,
    MULTI_DOF,
    CodecError,
    Dimension,
    Float64MultiArrayEncoder,
    JointPoint,
    JointStateDecoder,
    JointStateEncoder,
    MultiDOFPoint,
    Stamp,
    TrajectoryDecoder,
    TrajectoryEncoder,
    WrenchStampedEncoder,
    decode_clock,
    decode_clock_ns,
    decode_float64_multi_array,
    decode_wrench_stamped,
    encode_clock,
)

INT32 = st.integers(-(2**31), 2**31 - 1)
UINT32 = st.integers(0, 2**32 - 1)
# Any float64 bit pattern (NaN payloads, signalling NaNs, infinities, subnormals) and the usual ones.
FLOAT64 = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(0, 2**64 - 1).map(lambda bits: struct.unpack("<d", struct.pack("<Q", bits))[0]),
)
# UTF-8 text of any plane; no NUL (a C string ends at it) and no lone surrogates (not UTF-8).
TEXT = st.text(st.characters(exclude_categories=("Cs",), exclude_characters="\x00"), max_size=12)
# Frame names from empty to past every alignment the fields after them can take (ASCII and not).
FRAME = st.one_of(TEXT, st.text(st.characters(min_codepoint=33, max_codepoint=126), min_size=13, max_size=40))


def floats(max_size: int = 50) -> st.SearchStrategy[list[float]]:
    return st.lists(FLOAT64, max_size=max_size)


# ---------------------------------------------------------------- rclpy messages, compared bit for bit


def canonical(value: Any) -> Any:
    """A message as nested tuples, every float64 as its 8 bytes (NaN == NaN when the bits agree)."""
    if hasattr(value, "get_fields_and_field_types"):
        return tuple((name, canonical(getattr(value, name))) for name in value.get_fields_and_field_types())
    if isinstance(value, float):
        return struct.pack("<d", value)
    if isinstance(value, array.array | np.ndarray):
        return np.asarray(value, dtype=np.float64).tobytes()
    if isinstance(value, list | tuple):
        return tuple(canonical(item) for item in value)
    return value


def time_message(stamp: Stamp, kind: type = Time) -> Any:
    return kind(sec=stamp.sec, nanosec=stamp.nanosec)


def stamp_of(time: Time | Duration) -> Stamp:
    return Stamp(time.sec, time.nanosec)


def unreadable(data: bytes, message_type: type) -> bool:
    try:
        deserialize_message(data, message_type)
    except Exception:
        return True
    return False


def assert_wire_equal(ours: bytes, reference: bytes, message_type: type) -> None:
    """ours equals rclpy's bytes `reference` wherever rclpy reads a byte's value; see the module's docstring."""
    expected = canonical(deserialize_message(reference, message_type))
    assert canonical(deserialize_message(ours, message_type)) == expected, "rclpy reads another message from ours"
    assert unreadable(ours[:-1], message_type), "rclpy reads our bytes one byte shorter: they run past the content"
    assert len(ours) <= len(reference), f"ours has {len(ours)} bytes, rclpy's {len(reference)}"
    for index in np.flatnonzero(np.frombuffer(ours, np.uint8) != np.frombuffer(reference[: len(ours)], np.uint8)):
        flipped = bytearray(reference)
        flipped[index] ^= 0xFF
        assert ours[index] == 0, f"byte {index}: ours {ours[index]:#04x}, rclpy's {reference[index]:#04x}"
        assert not unreadable(bytes(flipped), message_type), f"byte {index} differs and is not padding"
        assert canonical(deserialize_message(bytes(flipped), message_type)) == expected, (
            f"byte {index} differs (ours {ours[index]:#04x}, rclpy's {reference[index]:#04x}) and rclpy reads it"
        )


# ---------------------------------------------------------------- the cases: messages, our codec both ways


@st.composite
def joint_states(draw: st.DrawFn) -> JointState:
    message = JointState(
        name=draw(st.lists(TEXT, max_size=8)),
        position=draw(floats()),
        velocity=draw(floats()),
        effort=draw(floats()),
    )
    message.header.stamp = Time(sec=draw(INT32), nanosec=draw(UINT32))
    message.header.frame_id = draw(TEXT)
    return message


def encode_joint_state(message: JointState) -> bytes:
    encoder = JointStateEncoder(message.name, message.header.frame_id)
    return encoder.encode(stamp_of(message.header.stamp), message.position, message.velocity, message.effort)


def joint_state_decoder() -> Callable[[bytes], JointState]:
    decoder = JointStateDecoder()  # one per test: the name cache sees every example's names in turn

    def decode(data: bytes) -> JointState:
        values = decoder.decode(data)
        message = JointState(
            name=list(values.names), position=values.position, velocity=values.velocity, effort=values.effort
        )
        message.header.stamp = time_message(values.stamp)
        message.header.frame_id = values.frame_id
        return message

    return decode


@st.composite
def float_arrays(draw: st.DrawFn) -> Float64MultiArray:
    message = Float64MultiArray(data=draw(floats()))
    message.layout.dim = [
        MultiArrayDimension(label=draw(TEXT), size=draw(UINT32), stride=draw(UINT32))
        for _ in range(draw(st.integers(0, 3)))
    ]
    message.layout.data_offset = draw(UINT32)
    return message


def encode_float_array(message: Float64MultiArray) -> bytes:
    dims = [Dimension(dim.label, dim.size, dim.stride) for dim in message.layout.dim]
    return Float64MultiArrayEncoder(dims, message.layout.data_offset).encode(message.data)


def float_array_decoder() -> Callable[[bytes], Float64MultiArray]:
    def decode(data: bytes) -> Float64MultiArray:
        values = decode_float64_multi_array(data)
        message = Float64MultiArray(data=values.data)
        message.layout.dim = [MultiArrayDimension(label=d.label, size=d.size, stride=d.stride) for d in values.dims]
        message.layout.data_offset = values.data_offset
        return message

    return decode


clocks = st.builds(lambda sec, nanosec: Clock(clock=Time(sec=sec, nanosec=nanosec)), INT32, UINT32)


def clock_decoder() -> Callable[[bytes], Clock]:
    return lambda data: Clock(clock=time_message(decode_clock(data)))


def _vector3(values: list[float]) -> Vector3:
    return Vector3(x=values[0], y=values[1], z=values[2])


def _transform(values: list[float]) -> Transform:
    x, y, z, w = values[3:]
    return Transform(translation=_vector3(values[:3]), rotation=Quaternion(x=x, y=y, z=z, w=w))


def _twist(values: list[float]) -> Twist:
    return Twist(linear=_vector3(values[:3]), angular=_vector3(values[3:]))


def _records(draw: st.DrawFn, width: int) -> list[list[float]]:
    return draw(st.lists(st.lists(FLOAT64, min_size=width, max_size=width), max_size=3))


def _multi_dof_point(transforms: Any, velocities: Any, accelerations: Any, time: Duration) -> Any:
    return MultiDOFJointTrajectoryPoint(
        transforms=[_transform(list(r)) for r in transforms],
        velocities=[_twist(list(r)) for r in velocities],
        accelerations=[_twist(list(r)) for r in accelerations],
        time_from_start=time,
    )


@st.composite
def multi_dof_trajectories(draw: st.DrawFn) -> MultiDOFJointTrajectory:
    points = [
        _multi_dof_point(
            _records(draw, 7), _records(draw, 6), _records(draw, 6), Duration(sec=draw(INT32), nanosec=draw(UINT32))
        )
        for _ in range(draw(st.integers(0, 4)))
    ]
    message = MultiDOFJointTrajectory(joint_names=draw(st.lists(TEXT, max_size=3)), points=points)
    message.header.stamp = Time(sec=draw(INT32), nanosec=draw(UINT32))
    message.header.frame_id = draw(TEXT)
    return message


def _transform_values(transform: Transform) -> list[float]:
    t, r = transform.translation, transform.rotation
    return [t.x, t.y, t.z, r.x, r.y, r.z, r.w]


def _twist_values(twist: Twist) -> list[float]:
    return [twist.linear.x, twist.linear.y, twist.linear.z, twist.angular.x, twist.angular.y, twist.angular.z]


def _records_array(records: list[list[float]], width: int) -> np.ndarray:
    return np.array(records, dtype=float).reshape(len(records), width)


def encode_multi_dof(message: MultiDOFJointTrajectory) -> bytes:
    points = [
        MultiDOFPoint(
            _records_array([_transform_values(t) for t in point.transforms], 7),
            _records_array([_twist_values(t) for t in point.velocities], 6),
            _records_array([_twist_values(t) for t in point.accelerations], 6),
            stamp_of(point.time_from_start),
        )
        for point in message.points
    ]
    encoder = TrajectoryEncoder(MULTI_DOF, message.joint_names, message.header.frame_id)
    return encoder.encode(stamp_of(message.header.stamp), points)


def multi_dof_decoder() -> Callable[[bytes], MultiDOFJointTrajectory]:
    decoder = TrajectoryDecoder(MULTI_DOF)

    def decode(data: bytes) -> MultiDOFJointTrajectory:
        values = decoder.decode(data)
        message = MultiDOFJointTrajectory(
            joint_names=list(values.joint_names),
            points=[
                _multi_dof_point(p.transforms, p.velocities, p.accelerations, time_message(p.time_from_start, Duration))
                for p in values.points
            ],
        )
        message.header.stamp = time_message(values.stamp)
        message.header.frame_id = values.frame_id
        return message

    return decode


@st.composite
def joint_trajectories(draw: st.DrawFn) -> JointTrajectory:
    points = [
        JointTrajectoryPoint(
            positions=draw(floats(10)),
            velocities=draw(floats(10)),
            accelerations=draw(floats(10)),
            effort=draw(floats(10)),
            time_from_start=Duration(sec=draw(INT32), nanosec=draw(UINT32)),
        )
        for _ in range(draw(st.integers(0, 4)))
    ]
    message = JointTrajectory(joint_names=draw(st.lists(TEXT, max_size=8)), points=points)
    message.header.stamp = Time(sec=draw(INT32), nanosec=draw(UINT32))
    message.header.frame_id = draw(TEXT)
    return message


def encode_joint_trajectory(message: JointTrajectory) -> bytes:
    points = [
        JointPoint(p.positions, p.velocities, p.accelerations, p.effort, stamp_of(p.time_from_start))
        for p in message.points
    ]
    encoder = TrajectoryEncoder(JOINT, message.joint_names, message.header.frame_id)
    return encoder.encode(stamp_of(message.header.stamp), points)


def joint_trajectory_decoder() -> Callable[[bytes], JointTrajectory]:
    decoder = TrajectoryDecoder(JOINT)

    def decode(data: bytes) -> JointTrajectory:
        values = decoder.decode(data)
        message = JointTrajectory(
            joint_names=list(values.joint_names),
            points=[
                JointTrajectoryPoint(
                    positions=p.positions,
                    velocities=p.velocities,
                    accelerations=p.accelerations,
                    effort=p.effort,
                    time_from_start=time_message(p.time_from_start, Duration),
                )
                for p in values.points
            ],
        )
        message.header.stamp = time_message(values.stamp)
        message.header.frame_id = values.frame_id
        return message

    return decode


@st.composite
def wrenches(draw: st.DrawFn) -> WrenchStamped:
    values = draw(st.lists(FLOAT64, min_size=6, max_size=6))
    message = WrenchStamped(wrench=Wrench(force=_vector3(values[:3]), torque=_vector3(values[3:])))
    message.header.stamp = Time(sec=draw(INT32), nanosec=draw(UINT32))
    message.header.frame_id = draw(FRAME)
    return message


def encode_wrench(message: WrenchStamped) -> bytes:
    force, torque = message.wrench.force, message.wrench.torque
    values = np.array([force.x, force.y, force.z, torque.x, torque.y, torque.z])
    return WrenchStampedEncoder(message.header.frame_id).encode(stamp_of(message.header.stamp), values)


def wrench_decoder() -> Callable[[bytes], WrenchStamped]:
    def decode(data: bytes) -> WrenchStamped:
        values = decode_wrench_stamped(data)
        wrench = values.wrench.tolist()
        message = WrenchStamped(wrench=Wrench(force=_vector3(wrench[:3]), torque=_vector3(wrench[3:])))
        message.header.stamp = time_message(values.stamp)
        message.header.frame_id = values.frame_id
        return message

    return decode


class Case(NamedTuple):
    """One message type: generated messages, our encoder from a message's values, a decoder to a message."""

    message_type: type
    messages: st.SearchStrategy[Any]
    encode: Callable[[Any], bytes]
    new_decoder: Callable[[], Callable[[bytes], Any]]


CASES = {
    "JointState": Case(JointState, joint_states(), encode_joint_state, joint_state_decoder),
    "Float64MultiArray": Case(Float64MultiArray, float_arrays(), encode_float_array, float_array_decoder),
    "Clock": Case(Clock, clocks, lambda message: encode_clock(stamp_of(message.clock)), clock_decoder),
    "MultiDOFJointTrajectory": Case(
        MultiDOFJointTrajectory, multi_dof_trajectories(), encode_multi_dof, multi_dof_decoder
    ),
    "JointTrajectory": Case(JointTrajectory, joint_trajectories(), encode_joint_trajectory, joint_trajectory_decoder),
    "WrenchStamped": Case(WrenchStamped, wrenches(), encode_wrench, wrench_decoder),
}
parametrize_cases = pytest.mark.parametrize("case", CASES.values(), ids=CASES.keys())


# ---------------------------------------------------------------- both directions against rclpy.serialization


@parametrize_cases
def test_decoding_rclpy_bytes_gives_the_message_values(case: Case) -> None:
    decode = case.new_decoder()

    @settings(max_examples=100, deadline=None)
    @given(case.messages)
    def check(message: Any) -> None:
        assert canonical(decode(serialize_message(message))) == canonical(message)

    check()


@parametrize_cases
def test_encoding_the_message_values_gives_rclpy_bytes(case: Case) -> None:
    @settings(max_examples=100, deadline=None)
    @given(case.messages)
    def check(message: Any) -> None:
        assert_wire_equal(case.encode(message), serialize_message(message), case.message_type)

    check()


def test_the_name_cache_follows_names_that_change() -> None:
    decoder = JointStateDecoder()
    for names, position in [(["a", "b"], [1.0, 2.0]), (["a", "b"], [3.0, 4.0]), (["b", "a"], [5.0, 6.0]), ([], [])]:
        values = decoder.decode(serialize_message(JointState(name=names, position=position)))
        assert values.names == tuple(names)
        assert values.position.tolist() == position


def test_an_encoder_follows_array_lengths_that_change() -> None:
    encoder = JointStateEncoder(["a", "b"])
    for position, velocity in [([1.0, 2.0], [3.0, 4.0]), ([5.0, 6.0], []), ([7.0, 8.0], [9.0, 10.0])]:
        message = deserialize_message(encoder.encode(Stamp(1, 2), position, velocity, []), JointState)
        assert (list(message.position), list(message.velocity), list(message.effort)) == (position, velocity, [])


@settings(max_examples=100, deadline=None)
@given(clocks)
def test_a_clock_read_as_nanoseconds_is_its_time(message: Clock) -> None:
    data = serialize_message(message)
    assert decode_clock_ns(data) == message.clock.sec * 1_000_000_000 + message.clock.nanosec
    for length in range(len(data)):  # not a Clock: refused with the reason decode_clock gives
        with pytest.raises(CodecError) as reason:
            decode_clock(data[:length])
        with pytest.raises(CodecError, match=re.escape(str(reason.value))):
            decode_clock_ns(data[:length])


def other_values(message: Any) -> Any:
    """The message with every float64 and every integer changed and its strings and lengths kept:
    the next message of a stream, in the same layout."""
    if hasattr(message, "get_fields_and_field_types"):
        changed = type(message)()
        for name in message.get_fields_and_field_types():
            setattr(changed, name, other_values(getattr(message, name)))
        return changed
    if isinstance(message, float):
        return -2.0 * message + 1.0
    if isinstance(message, int):
        return message ^ 1  # in the range of every int32 and uint32
    if isinstance(message, array.array | np.ndarray):
        return [other_values(float(value)) for value in message]
    if isinstance(message, list | tuple):
        return [other_values(item) for item in message]
    return message


STREAMED = ("JointState", "MultiDOFJointTrajectory", "JointTrajectory")


@pytest.mark.parametrize("case", [CASES[name] for name in STREAMED], ids=STREAMED)
def test_a_decoder_reads_each_message_of_a_stream_anew(case: Case) -> None:
    """The messages after the first in its layout (read at the offsets found then) give their own values.

    Our encoder's bytes repeat the layout to the padding; rclpy's may not (stale padding bytes)."""

    @settings(max_examples=100, deadline=None)
    @given(case.messages)
    def check(message: Any) -> None:
        decode = case.new_decoder()
        for sent in (message, other_values(message), message):
            for data in (case.encode(sent), serialize_message(sent)):
                assert canonical(decode(data)) == canonical(sent)

    check()


def _padded_to(data: bytes, size: int) -> bytes:
    assert len(data) <= size, f"{len(data)} bytes, more than the {size} of the message before"
    return data + bytes(size - len(data))  # bytes after a message's content are not read


@pytest.mark.parametrize(
    ("case", "first", "second"),
    [
        (
            CASES["JointState"],
            JointState(name=["a"], position=[1.0], velocity=[2.0]),
            JointState(name=["a"], position=[1.0], effort=[3.0]),
        ),
        (
            CASES["MultiDOFJointTrajectory"],
            MultiDOFJointTrajectory(
                points=[MultiDOFJointTrajectoryPoint(transforms=[Transform()], velocities=[Twist()])]
            ),
            MultiDOFJointTrajectory(points=[MultiDOFJointTrajectoryPoint(transforms=[Transform()])]),
        ),
        (
            CASES["JointTrajectory"],
            JointTrajectory(points=[JointTrajectoryPoint(positions=[1.0], velocities=[2.0])]),
            JointTrajectory(points=[JointTrajectoryPoint(positions=[1.0], accelerations=[2.0])]),
        ),
    ],
    ids=["JointState", "MultiDOFJointTrajectory", "JointTrajectory"],
)
def test_a_message_of_the_same_size_in_another_layout_is_read_as_its_own(case: Case, first: Any, second: Any) -> None:
    """Same size, same header, one sequence's length moved: the second message's values, not the first's layout."""
    decode = case.new_decoder()
    first_bytes = case.encode(first)
    assert canonical(decode(first_bytes)) == canonical(first)
    assert canonical(decode(_padded_to(case.encode(second), len(first_bytes)))) == canonical(second)


# ---------------------------------------------------------------- malformed bytes: one named error, never a crash


def _decoders() -> dict[str, Callable[[bytes], Any]]:
    return {
        "JointState": JointStateDecoder().decode,
        "Float64MultiArray": decode_float64_multi_array,
        "Clock": decode_clock,
        "MultiDOFJointTrajectory": TrajectoryDecoder(MULTI_DOF).decode,
        "JointTrajectory": TrajectoryDecoder(JOINT).decode,
        "WrenchStamped": decode_wrench_stamped,
    }


def _decode_or_codec_error(decode: Callable[[bytes], Any], data: bytes) -> None:
    """Decoding either gives values or raises CodecError with a one-line reason; nothing else."""
    try:
        decode(data)
    except CodecError as error:
        assert str(error) and "\n" not in str(error)


@parametrize_cases
def test_every_truncation_is_refused_with_a_codec_error(case: Case) -> None:
    decode = _decoders()[case.message_type.__name__]

    @settings(max_examples=25, deadline=None)
    @given(case.messages)
    def check(message: Any) -> None:
        data = case.encode(message)
        for length in range(len(data)):
            with pytest.raises(CodecError, match=r"^[^\n]+$"):
                decode(data[:length])

    check()


@parametrize_cases
def test_huge_or_corrupt_fields_give_values_or_a_codec_error(case: Case) -> None:
    decode = _decoders()[case.message_type.__name__]

    @settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
    @given(case.messages, st.data())
    def check(message: Any, data: st.DataObject) -> None:
        corrupted = bytearray(case.encode(message))
        if len(corrupted) >= 8:
            at = data.draw(st.integers(4, len(corrupted) - 4)) & ~3  # a word: a length, a count or half a float
            word = data.draw(st.sampled_from([0xFFFFFFFF, 0x7FFFFFFF, 0x80000000, len(corrupted)]) | UINT32)
            struct.pack_into("<I", corrupted, at, word)
        _decode_or_codec_error(decode, bytes(corrupted))

    check()


@pytest.mark.parametrize("decode", _decoders().values(), ids=_decoders().keys())
@settings(max_examples=200, deadline=None)
@given(st.binary(max_size=200))
def test_random_bytes_give_values_or_a_codec_error(decode: Callable[[bytes], Any], data: bytes) -> None:
    _decode_or_codec_error(decode, data)


def test_a_big_endian_or_invalid_utf8_message_is_refused_by_name() -> None:
    data = bytearray(serialize_message(JointState(name=["ab"])))
    with pytest.raises(CodecError, match="not little-endian CDR"):
        JointStateDecoder().decode(b"\x00\x00" + bytes(data[2:]))
    data[data.index(b"ab")] = 0xFF
    with pytest.raises(CodecError, match=r"name at byte \d+ is not UTF-8"):
        JointStateDecoder().decode(bytes(data))


def test_values_no_message_can_carry_are_refused_by_name() -> None:
    with pytest.raises(CodecError, match=r"header.stamp \(2147483648, 0\) does not fit"):
        JointStateEncoder([]).encode(Stamp(2**31, 0), [], [], [])
    with pytest.raises(CodecError, match="clock"):
        encode_clock(Stamp(0, -1))
    with pytest.raises(CodecError, match=r"points.transforms must have shape \(count, 7\)"):
        TrajectoryEncoder(MULTI_DOF, []).encode(Stamp(0, 0), [MultiDOFPoint(np.zeros(7), [], [], Stamp(0, 0))])
    with pytest.raises(CodecError, match=r"WrenchStamped: header.stamp \(-2147483649, 0\) does not fit"):
        WrenchStampedEncoder("tool0").encode(Stamp(-(2**31) - 1, 0), np.zeros(6))


def test_decoded_arrays_are_read_only_views() -> None:
    values = JointStateDecoder().decode(serialize_message(JointState(name=["a"], position=[1.0])))
    with pytest.raises(ValueError, match="read-only"):
        values.position[0] = 2.0
    wrench = decode_wrench_stamped(serialize_message(WrenchStamped())).wrench
    with pytest.raises(ValueError, match="read-only"):
        wrench[0] = 2.0


def test_a_wrench_encoder_writes_each_message_anew() -> None:
    """The buffer is reused: bytes handed out before are not changed by the next encode."""
    encoder = WrenchStampedEncoder("tool0")
    first = encoder.encode(Stamp(1, 2), np.arange(6.0))
    second = encoder.encode(Stamp(3, 4), -np.arange(6.0))
    for data, stamp, values in ((first, Stamp(1, 2), np.arange(6.0)), (second, Stamp(3, 4), -np.arange(6.0))):
        decoded = decode_wrench_stamped(data)
        assert (decoded.stamp, decoded.frame_id, decoded.wrench.tolist()) == (stamp, "tool0", values.tolist())


# ---------------------------------------------------------------- on the wire: raw subscriptions, serialized publish


class WireLoop:
    """Per message type, in one graph: an ordinary publisher and a raw subscription, and the reverse."""

    def __init__(self, graph: Graph, case: Case, name: str) -> None:
        self.graph = graph
        node = graph.node(f"wire_{name.lower()}")
        self.publisher = node.create_publisher(case.message_type, f"wire/{name}", 10)
        self.raw: list[bytes] = []
        self.messages: list[Any] = []
        node.create_subscription(case.message_type, f"wire/{name}", self.raw.append, 10, raw=True)
        node.create_subscription(case.message_type, f"wire/{name}", self.messages.append, 10)
        graph.spin_until(lambda: self.publisher.get_subscription_count() == 2, 10.0, f"{name}'s subscriptions")

    def send(self, message_or_bytes: Any) -> tuple[bytes, Any]:
        """Publish; the bytes the raw subscription takes and the message the ordinary one takes."""
        self.raw.clear()
        self.messages.clear()
        self.publisher.publish(message_or_bytes)
        self.graph.spin_until(lambda: self.raw and self.messages, 5.0, "the message back")
        return self.raw[0], self.messages[0]


@pytest.fixture(scope="module")
def wire_loops() -> Any:
    with Graph() as graph:
        yield {name: WireLoop(graph, case, name) for name, case in CASES.items()}


@parametrize_cases
def test_on_the_wire_our_bytes_are_rclpys_and_rclpy_nodes_read_ours(case: Case, wire_loops: dict) -> None:
    loop = wire_loops[case.message_type.__name__]
    decode = case.new_decoder()

    @settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
    @given(case.messages)
    def check(message: Any) -> None:
        ours = case.encode(message)
        on_the_wire, _ = loop.send(message)  # rclpy serializes
        assert len(ours) == len(on_the_wire)
        assert_wire_equal(ours, on_the_wire, case.message_type)
        assert canonical(decode(on_the_wire)) == canonical(message)
        raw, received = loop.send(ours)  # published as bytes
        assert raw == ours
        assert canonical(received) == canonical(message)

    check()
