"""The hot messages three ways: rclpy message objects, our CDR codecs, rosbags' serde.

Per message of a lockstep step (KR5, 6 joints; Example 2's circle for the reference), each
call timed alone (median of 2000 after 200 warm-up calls, the collector off):
- send: rclpy `build` (filling the message as the nodes do: robot_sim refills one
  JointState, the publishers build a new reference) + `serialize_message` (the
  typesupport conversion `publish` runs); ours `encode` (the values from numpy into the
  encoder's preallocated bytes; for the reference, from the PoseReference sample, quaternion
  included, as a publisher would); rosbags: its message dataclasses built + `serialize_cdr`;
- receive: rclpy `deserialize_message` (what `take` runs) + `parse` (the package's
  conversion of the received message: JointOrder.positions, reference_samples,
  np.asarray(data)); ours `decode` (numpy views at the computed offsets; the joint names
  decoded once and then skipped while their bytes repeat) + `our parse` (what the nodes do
  with the decoded numbers: JointOrder.read, pose_samples, joint_samples; nothing for the
  arrays; for the wrench, the controller's check of its six values); rosbags `deserialize_cdr`.
The bytes each way are the same message (test/test_codecs.py checks ours against rclpy).

Run alone: python -m benchmarks.message_codecs
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np
from geometry_msgs.msg import WrenchStamped
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.typesys import Stores, get_typestore
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint, MultiDOFJointTrajectory

import benchmarks  # noqa: F401 - isolates ROS before anything starts it
from benchmarks.lockstep_graph import EXAMPLE, example_circle
from benchmarks.report import collector_off, median_call_us, render
from control_core.model.robot_model import RobotModel
from ros_adapters.codecs import (
    JOINT,
    MULTI_DOF,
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
    decode_float64_multi_array,
    decode_wrench_stamped,
    encode_clock,
)
from ros_adapters.codecs.trajectories import MultiDOFPointsEncoder
from ros_adapters.joint_order import JointOrder
from ros_adapters.messages import (
    ReferencePointValues,
    float_array,
    joint_reference_samples,
    joint_samples,
    pose_samples,
    reference_point_numbers,
    reference_points_message,
    reference_samples,
    time_msg,
    time_ns,
)
from ros_adapters.wrench import checked_wrench, wrench_vector

STAMP_NS = 1_230_000_000
SENSOR_FRAME = "tool0"
MAX_WRENCH = 10_000.0  # kinematic_controller's max_wrench default
TASK_ERROR_LABEL = "position_x,position_y,position_z,axis_z"

COLUMNS = [
    ("label", "message"),
    ("bytes", "bytes"),
    ("build_us", "build"),
    ("serialize_us", "serialize"),
    ("rclpy_send_us", "rclpy send"),
    ("encode_us", "encode"),
    ("rosbags_send_us", "rosbags send"),
    ("deserialize_us", "deserialize"),
    ("parse_us", "parse"),
    ("rclpy_receive_us", "rclpy recv"),
    ("decode_us", "decode"),
    ("decoded_parse_us", "our parse"),
    ("ours_receive_us", "ours recv"),
    ("rosbags_receive_us", "rosbags recv"),
    ("send_speedup", "send x"),
    ("receive_speedup", "recv x"),
]


class MessageCase(NamedTuple):
    """One message: how the package builds, parses, encodes and decodes it, and its rosbags twin."""

    label: str
    message_type: type
    build: Callable[[], Any]
    parse: Callable[[Any], Any]
    encode: Callable[[], bytes]
    decode: Callable[[bytes], Any]
    decoded_parse: Callable[[Any], Any] | None  # the nodes' use of the decoded values, if any
    rosbags_type: str
    rosbags_build: Callable[[], Any]


class RosbagsMessages:
    """The same messages as rosbags' Jazzy typestore dataclasses."""

    def __init__(self) -> None:
        self.store = get_typestore(Stores.ROS2_JAZZY)
        self.types = self.store.types

    def _type(self, name: str) -> Any:
        return self.types[name]

    def header(self, stamp_ns: int, frame_id: str) -> Any:
        return self._type("std_msgs/msg/Header")(stamp=self.time(stamp_ns), frame_id=frame_id)

    def time(self, ns: int, kind: str = "builtin_interfaces/msg/Time") -> Any:
        sec, nanosec = divmod(ns, 1_000_000_000)
        return self._type(kind)(sec=sec, nanosec=nanosec)

    def joint_state(self, names: list[str], q: np.ndarray) -> Any:
        return self._type("sensor_msgs/msg/JointState")(
            header=self.header(STAMP_NS, ""), name=names, position=q.copy(), velocity=q.copy(), effort=q.copy()
        )

    def float_array(self, values: np.ndarray, label: str = "") -> Any:
        dims = [self._type("std_msgs/msg/MultiArrayDimension")(label=label, size=len(values), stride=len(values))]
        layout = self._type("std_msgs/msg/MultiArrayLayout")(dim=dims if label else [], data_offset=0)
        return self._type("std_msgs/msg/Float64MultiArray")(layout=layout, data=values.copy())

    def clock(self) -> Any:
        return self._type("rosgraph_msgs/msg/Clock")(clock=self.time(STAMP_NS))

    def reference(self, points: list[MultiDOFPoint]) -> Any:
        vector = self._type("geometry_msgs/msg/Vector3")
        quaternion = self._type("geometry_msgs/msg/Quaternion")
        transform = self._type("geometry_msgs/msg/Transform")
        twist = self._type("geometry_msgs/msg/Twist")

        def twist_of(values: np.ndarray) -> Any:
            return twist(linear=vector(*values[:3]), angular=vector(*values[3:]))

        messages = [
            self._type("trajectory_msgs/msg/MultiDOFJointTrajectoryPoint")(
                transforms=[transform(translation=vector(*t[:3]), rotation=quaternion(*t[3:])) for t in p.transforms],
                velocities=[twist_of(v) for v in p.velocities],
                accelerations=[twist_of(a) for a in p.accelerations],
                time_from_start=self.time(p.time_from_start.ns, "builtin_interfaces/msg/Duration"),
            )
            for p in points
        ]
        return self._type("trajectory_msgs/msg/MultiDOFJointTrajectory")(
            header=self.header(STAMP_NS, "base_link"), joint_names=[], points=messages
        )

    def wrench(self, values: np.ndarray) -> Any:
        vector = self._type("geometry_msgs/msg/Vector3")
        wrench = self._type("geometry_msgs/msg/Wrench")(force=vector(*values[:3]), torque=vector(*values[3:]))
        return self._type("geometry_msgs/msg/WrenchStamped")(header=self.header(STAMP_NS, SENSOR_FRAME), wrench=wrench)

    def joint_reference(self, names: list[str], q: np.ndarray) -> Any:
        point = self._type("trajectory_msgs/msg/JointTrajectoryPoint")(
            positions=q.copy(),
            velocities=q.copy(),
            accelerations=q.copy(),
            effort=np.empty(0),
            time_from_start=self.time(0, "builtin_interfaces/msg/Duration"),
        )
        return self._type("trajectory_msgs/msg/JointTrajectory")(
            header=self.header(STAMP_NS, ""), joint_names=names, points=[point]
        )


def cases() -> list[MessageCase]:
    robot = RobotModel.shipped(EXAMPLE.sim["robot"])
    names = list(robot.joint_names)
    q = robot.initial_positions + 0.1
    joint_order = JointOrder(names)
    circle = example_circle(EXAMPLE)
    samples = [(k * 10_000_000, circle.sample(1.23 + k * 0.01)) for k in range(10)]
    rosbags = RosbagsMessages()
    stamp = Stamp.from_ns(STAMP_NS)

    state_message = JointState(name=names)  # robot_sim's: built once, refilled per publish

    def build_state() -> JointState:
        state_message.position = q.tolist()
        state_message.velocity = q.tolist()
        state_message.effort = q.tolist()
        state_message.header.stamp = time_msg(STAMP_NS)
        return state_message

    state_encoder = JointStateEncoder(names)
    command_encoder = Float64MultiArrayEncoder()
    task_error_encoder = Float64MultiArrayEncoder.labelled(TASK_ERROR_LABEL, 4)
    reference_encoder = MultiDOFPointsEncoder([], "base_link")  # the pose publishers' path
    point_values = ReferencePointValues()
    wrench_encoder = WrenchStampedEncoder(SENSOR_FRAME)
    wrench = np.array([1.5, -2.25, 10.125, 0.0625, -0.03125, 0.5])
    wrench_message = WrenchStamped()  # robot_sim's old path: built once, refilled per publish
    wrench_message.header.frame_id = SENSOR_FRAME

    def build_wrench() -> WrenchStamped:
        wrench_message.header.stamp = time_msg(STAMP_NS)
        force, torque = wrench_message.wrench.force, wrench_message.wrench.torque
        force.x, force.y, force.z, torque.x, torque.y, torque.z = wrench.tolist()
        return wrench_message

    joint_reference_encoder = TrajectoryEncoder(JOINT, names)
    empty = np.empty(0)

    def joint_reference() -> JointTrajectory:
        message = JointTrajectory(
            joint_names=names,
            points=[JointTrajectoryPoint(positions=q.tolist(), velocities=q.tolist(), accelerations=q.tolist())],
        )
        message.header.stamp = time_msg(STAMP_NS)
        return message

    def reference_with(count: int) -> MessageCase:
        label = "MultiDOFJointTrajectory (reference, 1 point)" if count == 1 else f"  ... {count} points"
        chosen = samples[:count]
        return MessageCase(
            label,
            MultiDOFJointTrajectory,
            lambda: reference_points_message(chosen, STAMP_NS, "base_link", ""),
            reference_samples,
            lambda: reference_encoder.encode(
                Stamp.from_ns(STAMP_NS), [(point_values(s), Stamp.from_ns(t)) for t, s in chosen]
            ),
            TrajectoryDecoder(MULTI_DOF).decode,
            lambda values: pose_samples(values.stamp.ns, values.points),
            "trajectory_msgs/msg/MultiDOFJointTrajectory",
            lambda: rosbags.reference([reference_point_numbers(s, t) for t, s in chosen]),
        )

    return [
        MessageCase(
            "JointState (joint_states, 6 joints)",
            JointState,
            build_state,
            joint_order.positions,
            lambda: state_encoder.encode(Stamp.from_ns(STAMP_NS), q, q, q),
            JointStateDecoder().decode,
            lambda values: joint_order.read(values.names, values.position, "positions"),
            "sensor_msgs/msg/JointState",
            lambda: rosbags.joint_state(names, q),
        ),
        MessageCase(
            "Float64MultiArray (velocity_commands)",
            Float64MultiArray,
            lambda: float_array(q),
            lambda message: np.asarray(message.data),
            lambda: command_encoder.encode(q),
            decode_float64_multi_array,
            None,
            "std_msgs/msg/Float64MultiArray",
            lambda: rosbags.float_array(q),
        ),
        MessageCase(
            "Float64MultiArray (task_error, labelled)",
            Float64MultiArray,
            lambda: float_array(q[:4], TASK_ERROR_LABEL),
            lambda message: np.asarray(message.data),
            lambda: task_error_encoder.encode(q[:4]),
            decode_float64_multi_array,
            None,
            "std_msgs/msg/Float64MultiArray",
            lambda: rosbags.float_array(q[:4], TASK_ERROR_LABEL),
        ),
        MessageCase(
            "Clock (/clock)",
            Clock,
            lambda: Clock(clock=time_msg(STAMP_NS)),
            lambda message: message.clock.sec * 1_000_000_000 + message.clock.nanosec,
            lambda: encode_clock(Stamp.from_ns(STAMP_NS)),
            decode_clock,
            None,
            "rosgraph_msgs/msg/Clock",
            rosbags.clock,
        ),
        reference_with(1),
        reference_with(10),
        MessageCase(
            "JointTrajectory (joint_reference, 1 point)",
            JointTrajectory,
            joint_reference,
            lambda message: joint_reference_samples(message, names),
            lambda: joint_reference_encoder.encode(stamp, [JointPoint(q, q, q, empty, Stamp(0, 0))]),
            TrajectoryDecoder(JOINT).decode,
            lambda values: joint_samples(values.stamp.ns, values.joint_names, values.points, names),
            "trajectory_msgs/msg/JointTrajectory",
            lambda: rosbags.joint_reference(names, q),
        ),
        MessageCase(
            "WrenchStamped (wrench, the wrist sensor)",
            WrenchStamped,
            build_wrench,
            lambda message: (time_ns(message.header.stamp), checked_wrench(wrench_vector(message), MAX_WRENCH)),
            lambda: wrench_encoder.encode(stamp, wrench),
            decode_wrench_stamped,
            lambda values: (values.stamp.ns, checked_wrench(values.wrench, MAX_WRENCH)),
            "geometry_msgs/msg/WrenchStamped",
            lambda: rosbags.wrench(wrench),
        ),
    ]


def measure(case: MessageCase, store: Any) -> dict[str, Any]:
    message = case.build()
    data = serialize_message(message)
    wire = case.encode()
    received = deserialize_message(data, case.message_type)
    decoded = case.decode(wire)
    rosbags_message = case.rosbags_build()
    row = {
        "label": case.label,
        "bytes": len(wire),
        "build_us": median_call_us(case.build),
        "serialize_us": median_call_us(lambda: serialize_message(message)),
        "encode_us": median_call_us(case.encode),
        "rosbags_send_us": median_call_us(lambda: store.serialize_cdr(case.rosbags_build(), case.rosbags_type)),
        "deserialize_us": median_call_us(lambda: deserialize_message(wire, case.message_type)),
        "parse_us": median_call_us(lambda: case.parse(received)),
        "decode_us": median_call_us(lambda: case.decode(wire)),
        "decoded_parse_us": median_call_us(lambda: case.decoded_parse(decoded)) if case.decoded_parse else 0.0,
        "rosbags_receive_us": median_call_us(lambda: store.deserialize_cdr(wire, case.rosbags_type)),
    }
    assert bytes(store.serialize_cdr(rosbags_message, case.rosbags_type)) == wire, f"{case.label}: rosbags' bytes"
    row["rclpy_send_us"] = row["build_us"] + row["serialize_us"]
    row["rclpy_receive_us"] = row["deserialize_us"] + row["parse_us"]
    row["send_speedup"] = row["rclpy_send_us"] / row["encode_us"]
    row["ours_receive_us"] = row["decode_us"] + row["decoded_parse_us"]
    row["receive_speedup"] = row["rclpy_receive_us"] / row["ours_receive_us"]
    return row


def run() -> dict[str, Any]:
    store = RosbagsMessages().store
    with collector_off():
        rows = [measure(case, store) for case in cases()]
    return {
        "name": "message_codecs",
        "title": "hot messages: rclpy objects vs our CDR codecs vs rosbags' serde (median us per call)",
        "columns": COLUMNS,
        "rows": rows,
        "notes": [
            "rclpy send = build + serialize_message; rclpy recv = deserialize_message + the package's parse; "
            "encode / decode: ros_adapters.codecs, ours recv = decode + our parse (the nodes' path); "
            "rosbags send = its dataclasses + serialize_cdr, recv = "
            "deserialize_cdr (a dataclass with numpy arrays, no parse); x = rclpy / ours.",
            "Every encoder's bytes equal rosbags' serialize_cdr output (checked here) and rclpy's serialization "
            "(test/test_codecs.py).",
        ],
    }


def main() -> int:
    print(render(run()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
