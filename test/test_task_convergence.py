"""Every task converges through the lockstep graph toward Example 1's target (KR5, F = -2 r):
settle time (every |r_i| < 1e-3 from then on) and final error, one run per task."""

from __future__ import annotations

import numpy as np
import pytest
from std_msgs.msg import Float64MultiArray

from graph_tools.examples import EXAMPLES
from kinematic_controller.node import KinematicControllerNode
from robot_sim.node import RobotSimNode
from task_publishers.constant_pose import ConstantPosePublisherNode

EXAMPLE = EXAMPLES["example1_linear"]
CYCLES = 600

#: task parameters -> the settle time measured [s] (the bound asserted is 10 % above it)
TASKS = {
    "pose": ({"task": "pose"}, 3.03),
    # exp(-2 t) 0.3 < 1e-3 from t = ln(300) / 2 = 2.85 s: the law is exact on the position alone
    "position": ({"task": "position"}, 2.85),
    "position_and_axis": ({"task": "position_and_axis", "aligned_axis": "z"}, 3.01),
    "partial_pose": ({"task": "partial_pose", "position_components": "xz", "aligned_axes": "y"}, 3.01),
    "stack": (
        {
            "tasks": ["reach", "upright"],
            "reach.type": "position",
            "upright.type": "partial_pose",
            "upright.position_components": "",
            "upright.aligned_axes": "z",
        },
        3.01,
    ),
}


@pytest.mark.parametrize("name", sorted(TASKS))
def test_every_task_settles_on_example_1s_target(graph, name):
    parameters, measured = TASKS[name]
    errors: list[np.ndarray] = []
    graph.node("monitor").create_subscription(
        Float64MultiArray, "task_error", lambda m: errors.append(np.array(m.data)), 1000
    )
    sim = graph.add(RobotSimNode, mode="lockstep", **EXAMPLE.sim)
    graph.add(KinematicControllerNode, use_sim_time=True, control_function="linear", gain=2.0, **parameters)
    graph.add(ConstantPosePublisherNode, use_sim_time=True, **EXAMPLE.publisher_parameters)
    graph.spin_until(lambda: sim.sim.steps >= CYCLES and len(errors) >= CYCLES, 60, f"{CYCLES} cycles")
    largest = np.array([np.max(np.abs(r)) for r in errors[:CYCLES]])
    above = np.flatnonzero(largest >= 1e-3)
    settle = (above[-1] + 1) * 0.01 if above.size else 0.0
    print(f"{name}: settles at {settle:.2f} s, final max |r_i| {largest[-1]:.2e}")
    assert largest[-1] < 1e-3 and settle <= 1.1 * measured, f"{name}: settles at {settle:.2f} s"
