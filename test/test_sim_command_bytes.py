"""robot_sim takes its command topics as bytes (raw subscriptions): bytes that are no Float64MultiArray are refused.

Any publisher can put any bytes on a topic (rclpy's `Publisher.publish` sends `bytes` as
they are); the sim refuses what does not decode, counts it as a rejected command, does not
step, and takes the next good command.
"""

from __future__ import annotations

import numpy as np
from rclpy.serialization import serialize_message
from std_msgs.msg import Float64MultiArray

from control_core.simulation.simulator import Interface
from robot_sim.node import RobotSimNode


def test_command_bytes_that_are_no_float_array_are_refused_counted_and_change_nothing(graph):
    sim = graph.add(RobotSimNode, mode="lockstep")
    commands = graph.node("probe").create_publisher(Float64MultiArray, "velocity_commands", 10)
    graph.spin_until(lambda: commands.get_subscription_count() > 0, 10, "the sim's velocity_commands subscription")
    good = serialize_message(Float64MultiArray(data=[0.5] * 6))
    malformed = [
        good[:4],  # the encapsulation header alone
        good[:-3],  # the last value cut short
        b"\x00\x00" + good[2:],  # big-endian CDR
        good[:4] + b"\xff\xff\xff\xff" + good[8:],  # 4294967295 layout dimensions
        good[:12] + b"\xff\xff\xff\x7f" + good[16:],  # 2^31 - 1 values
    ]
    start = sim.sim.q.copy()
    for data in malformed:
        commands.publish(data)
    graph.spin_until(
        lambda: sim.sim.counters[Interface.VELOCITY].rejected == len(malformed), 10, "every malformed command refused"
    )
    assert sim.sim.steps == 0
    np.testing.assert_array_equal(sim.sim.q, start)
    assert "velocity" in sim.last_rejection and "std_msgs/Float64MultiArray" in sim.last_rejection

    commands.publish(good)
    graph.spin_until(lambda: sim.sim.steps == 1, 10, "one step for the good command after them")
    np.testing.assert_allclose(sim.sim.q, start + 0.005, atol=1e-15)
