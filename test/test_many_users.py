"""Many users on one machine: graphs in different namespaces (`--ros-args -r __ns:=/arm1`,
`/arm2`) and in different ROS domain ids never hear each other.

In this run's domain: Example 1 in /arm1, and a robot_sim alone in /arm2. In a second domain
(reserved like the first): robot_sim and kinematic_controller in /arm1 too, the same topic
names as the first domain's /arm1, with no publisher. If any of them heard another graph,
a robot would move that has no reference (/arm2, or the second domain's /arm1), or the first
/arm1 would see states at q_0 again after it moved.
"""

from __future__ import annotations

import os

import numpy as np
import pytest
import rclpy
from control_core.examples import EXAMPLES, law_for, trajectory_for
from diagnostic_msgs.msg import DiagnosticArray
from processes import ros_args
from rclpy.experimental import EventsExecutor
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from control_core.model.robot_model import Kinematics, RobotModel
from graph_tools.isolation import reserve_domain_ids
from graph_tools.processes import Process, stop

pytestmark = pytest.mark.process

EXAMPLE = EXAMPLES["example1_linear"]
KR5 = RobotModel.shipped("kuka_kr5")


class Monitor:
    """States, commands and robot_sim's diagnostics per namespace, in one domain."""

    def __init__(self, node, namespaces: list[str]) -> None:
        self.states = {ns: [] for ns in namespaces}
        self.commands = {ns: [] for ns in namespaces}
        self.sims: dict[str, dict[str, str]] = {}
        for ns in namespaces:
            node.create_subscription(
                JointState, f"{ns}/joint_states", lambda m, ns=ns: self.states[ns].append(np.array(m.position)), 1000
            )
            node.create_subscription(
                Float64MultiArray, f"{ns}/velocity_commands", lambda m, ns=ns: self.commands[ns].append(m.data), 1000
            )
        node.create_subscription(DiagnosticArray, "/diagnostics", self.on_diagnostics, 100)

    def on_diagnostics(self, message: DiagnosticArray) -> None:
        for status in message.status:
            if status.name == "robot_sim":  # hardware_id is the node's full name: /arm1/robot_sim
                self.sims[status.hardware_id] = {kv.key: kv.value for kv in status.values}


def test_graphs_in_other_namespaces_and_domains_never_hear_each_other(graph, tmp_path):
    other_domain = reserve_domain_ids()[0]
    assert str(other_domain) != os.environ["ROS_DOMAIN_ID"]
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=other_domain)
    other_executor = EventsExecutor(context=context)
    other_node = rclpy.create_node("other_domain_monitor", context=context)
    other_executor.add_node(other_node)
    here = Monitor(graph.node("monitor"), ["/arm1", "/arm2"])
    there = Monitor(other_node, ["/arm1"])
    processes: list[Process] = []

    def start(name: str, namespace: str, domain: int | None = None, **parameters: object) -> None:
        directory = tmp_path / f"{len(processes):02d}_{namespace.strip('/')}_{name}"
        directory.mkdir()
        saved = os.environ["ROS_DOMAIN_ID"]
        os.environ["ROS_DOMAIN_ID"] = str(domain) if domain is not None else saved
        try:
            processes.append(Process(name, [*ros_args(**parameters), "-r", f"__ns:={namespace}"], directory))
        finally:
            os.environ["ROS_DOMAIN_ID"] = saved

    def spin_until(condition, timeout: float, what: str) -> None:
        def both() -> bool:
            other_executor.spin_once(timeout_sec=0.0)
            return condition()

        try:
            graph.spin_until(both, timeout, what)
        except AssertionError as failure:
            text = "\n".join(f"--- {p.log_path.parent.name}\n{p.tail()}" for p in processes)
            raise AssertionError(f"{failure}\n{text}") from None

    try:
        start("robot_sim", "/arm1", mode="realtime", **EXAMPLE.sim)
        start("robot_sim", "/arm2", mode="realtime", **EXAMPLE.sim)
        start("robot_sim", "/arm1", other_domain, mode="realtime", **EXAMPLE.sim)
        start("kinematic_controller", "/arm1", other_domain, **EXAMPLE.controller)
        spin_until(
            lambda: here.states["/arm1"] and here.states["/arm2"] and there.states["/arm1"],
            30,
            "the three sims' joint_states",
        )
        q0 = here.states["/arm1"][0]
        start("kinematic_controller", "/arm1", **EXAMPLE.controller)
        start(EXAMPLE.publisher, "/arm1", **EXAMPLE.publisher_parameters)

        task = law_for(EXAMPLE, KR5).task
        target = trajectory_for(EXAMPLE, KR5, q0).sample(0.0)
        kinematics = Kinematics(KR5)

        def error(q: np.ndarray) -> float:
            kinematics.update(q)
            return float(np.max(np.abs(task.evaluate(kinematics, target).value)))

        spin_until(lambda: error(here.states["/arm1"][-1]) < 1e-3, 40, "/arm1 of this domain to converge")
        spin_until(lambda: len(here.sims) == 2 and len(there.sims) == 1, 5, "every sim's /diagnostics")
        graph.spin_for(1.5)  # a /diagnostics period more, after the convergence
        other_executor.spin_once(timeout_sec=0.0)
        alive = {p.log_path.parent.name: p.exited() for p in processes}
        assert all(code is None for code in alive.values()), alive

        moved = next(i for i, q in enumerate(here.states["/arm1"]) if np.any(q != q0))
        back = [q for q in here.states["/arm1"][moved:] if np.array_equal(q, q0)]
        assert not back, f"/arm1 heard {len(back)} states at q_0 after it moved: another graph's"
        for where, states in (("/arm2 here", here.states["/arm2"]), ("/arm1 there", there.states["/arm1"])):
            still = all(np.array_equal(q, q0) for q in states)
            assert still, f"the robot of {where} moved: it heard another graph's commands"
        assert not here.commands["/arm2"], f"{len(here.commands['/arm2'])} commands on /arm2, which has no controller"
        assert not there.commands["/arm1"], "the other domain's controller commanded: it heard this domain's reference"
        assert here.sims["/arm2/robot_sim"]["accepted_commands"] == "0", here.sims
        assert there.sims["/arm1/robot_sim"]["accepted_commands"] == "0", there.sims
        assert int(here.sims["/arm1/robot_sim"]["accepted_commands"]) > 100, here.sims
        print(
            f"domain {os.environ['ROS_DOMAIN_ID']}: /arm1 converged "
            f"({here.sims['/arm1/robot_sim']['accepted_commands']} commands), /arm2 took 0 commands in "
            f"{len(here.states['/arm2'])} states; domain {other_domain}: "
            f"/arm1 took 0 commands in {len(there.states['/arm1'])} states"
        )
    finally:
        stop(processes, wait=5.0)
        other_executor.shutdown()
        other_node.destroy_node()
        rclpy.shutdown(context=context)
