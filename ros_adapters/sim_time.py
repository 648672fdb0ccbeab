"""Sim time from a node's own raw `/clock` subscription, so each tick is taken once.

With use_sim_time, rclpy's TimeSource subscribes `/clock` itself: every tick is taken,
deserialized into a rosgraph_msgs/Clock object and handed to its callback, which sets the
node's ROS time. A node that also answers the ticks (a task publisher on sim time) then takes
each tick twice, and the sim writes it to one more reader. `SimTime` ends the TimeSource's
subscription and sets the node's time the way TimeSource.clock_callback does (the same
rclpy Time on every clock attached to it) from the ticks the node decodes anyway.

If use_sim_time is switched off and on again later, the TimeSource subscribes again by itself
(rclpy's own behaviour): the node's time keeps following `/clock` either way.
"""

from __future__ import annotations

from rclpy.clock_type import ClockType
from rclpy.node import Node
from rclpy.time import Time


class SimTime:
    """Takes over `node`'s TimeSource /clock subscription; `set(ns)` is what its callback did."""

    def __init__(self, node: Node) -> None:
        # rclpy keeps these private; TimeSource.clock_callback reads and writes the same two.
        self._time_source = node._time_source
        subscription = self._time_source._clock_sub
        if subscription is not None:
            node.destroy_subscription(subscription)
            self._time_source._clock_sub = None
        self._clocks = self._time_source._associated_clocks

    def set(self, stamp_ns: int) -> None:
        """The node's ROS time is now stamp_ns (a /clock tick's time)."""
        time = Time(nanoseconds=stamp_ns, clock_type=ClockType.ROS_TIME)
        self._time_source._last_time_set = time  # a clock attached later starts from it
        for clock in self._clocks:
            clock.set_ros_time_override(time)
