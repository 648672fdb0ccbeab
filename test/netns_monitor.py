"""A monitor to run inside a network namespace (where the test's own rclpy cannot hear): prints
each joint_states and velocity_commands message it receives as one line on stdout,
    S <monotonic s> <stamp ns> q_1 ... q_n qd_1 ... qd_n
    C <monotonic s> u_1 ... u_n
(time.monotonic() is the machine's, the same in every namespace), until SIGINT or SIGTERM."""

from __future__ import annotations

import signal
import sys
import time

import rclpy
from rclpy.experimental import EventsExecutor
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray


def main() -> int:
    rclpy.init()
    signal.signal(signal.SIGTERM, lambda *_: rclpy.try_shutdown())
    node = rclpy.create_node("netns_monitor")

    def state(message: JointState) -> None:
        stamp = message.header.stamp.sec * 1_000_000_000 + message.header.stamp.nanosec
        numbers = " ".join(repr(v) for v in [*message.position, *message.velocity])
        print(f"S {time.monotonic()!r} {stamp} {numbers}", flush=True)

    def command(message: Float64MultiArray) -> None:
        print(f"C {time.monotonic()!r} {' '.join(repr(v) for v in message.data)}", flush=True)

    node.create_subscription(JointState, "joint_states", state, 1000)
    node.create_subscription(Float64MultiArray, "velocity_commands", command, 1000)
    executor = EventsExecutor()
    executor.add_node(node)
    try:
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
