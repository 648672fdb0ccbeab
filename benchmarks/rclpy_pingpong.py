"""The floor of the 1 kHz loop: a bare rclpy ping-pong between two processes.

What any rclpy user gets for the loop of benchmarks/realtime_loop_1khz.py, with nothing of
this package: rclpy message objects; QoS depth 10, but 1 for the controller's joint_states
(as kinematic_controller's in wall time: only the newest state is worth answering); and the
main loop our nodes run (ros_adapters/spinning.py, written out here in rclpy alone): an
EventsExecutor (with this rclpy, SingleThreadedExecutor misses about three times as many
1 kHz ticks and MultiThreadedExecutor stalls for seconds), spun with spin_once(timeout_sec=0.1)
from the main thread (spin() without a timeout never wakes in rclpy 7.1.6), and gc.freeze()
after start-up.

- `sim`: a 1 kHz wall timer; each tick integrates the velocity command held last,
  q_{k+1} = q_k + u dt (the ideal velocity interface of robot_sim), and publishes a new
  sensor_msgs/JointState of the KR5's size (6 names, positions, velocities = the u it
  integrated, efforts), stamped with the node clock's now;
- `controller`: answers each joint_states with a std_msgs/Float64MultiArray of 6 values,
  u = -q (a decay to zero: u changes with every state, so the benchmark's monitor matches
  each command to the state it answers bit for bit, as it does for ours).

Run by file path, `python benchmarks/rclpy_pingpong.py sim|controller [--dt 0.001]`, so that
it imports nothing of the `benchmarks` package (which would reserve another ROS domain): it
inherits the parent's ROS_DOMAIN_ID and LOCALHOST discovery. Ends on SIGINT.
"""

from __future__ import annotations

import argparse
import gc

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

JOINTS = [f"joint_a{index}" for index in range(1, 7)]  # the KR5's names: the same message size
START = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6]  # [rad]
DEPTH = 10
STATE_DEPTH = 1  # the controller's joint_states


class FloorSim(Node):
    """A wall timer at 1/DT: integrate the held command, publish the state."""

    def __init__(self, dt: float) -> None:
        super().__init__("floor_sim")
        self.dt = dt
        self.position = list(START)
        self.command = [0.0] * len(JOINTS)
        self.publisher = self.create_publisher(JointState, "joint_states", DEPTH)
        self.create_subscription(Float64MultiArray, "velocity_commands", self.on_command, DEPTH)
        self.create_timer(dt, self.tick)

    def on_command(self, message: Float64MultiArray) -> None:
        self.command = list(message.data)

    def tick(self) -> None:
        velocity = self.command
        self.position = [q + u * self.dt for q, u in zip(self.position, velocity, strict=True)]
        message = JointState(name=JOINTS, position=self.position, velocity=velocity, effort=[0.0] * len(JOINTS))
        message.header.stamp = self.get_clock().now().to_msg()
        self.publisher.publish(message)


class FloorController(Node):
    """Answers every joint_states with u = -q."""

    def __init__(self) -> None:
        super().__init__("floor_controller")
        self.publisher = self.create_publisher(Float64MultiArray, "velocity_commands", DEPTH)
        self.create_subscription(JointState, "joint_states", self.on_state, STATE_DEPTH)

    def on_state(self, message: JointState) -> None:
        self.publisher.publish(Float64MultiArray(data=[-q for q in message.position]))


ROLES = ("sim", "controller")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("role", choices=ROLES)
    parser.add_argument("--dt", type=float, default=0.001, help="the sim's timer period [s] (default %(default)s)")
    arguments = parser.parse_args(argv)
    rclpy.init()
    node = FloorSim(arguments.dt) if arguments.role == "sim" else FloorController()
    executor = EventsExecutor()
    executor.add_node(node)
    gc.freeze()
    try:
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
