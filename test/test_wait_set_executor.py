"""WaitSetExecutor (ros_adapters/wait_set_executor.py, the benchmarks' wait-set executor)
against what rclpy's executors do.

Each case checks one duty against an independent witness: a sim-time timer fires at the
/clock stamps a test publishes, a parameter set through the node's own services (a
parameter client in another context) reaches the node's callback and a refusal comes back
whole, the /clock subscription that use_sim_time creates and destroys is served and let go,
a subscription left quiet for longer than EVENT_PERIOD still gets its message in a busy
loop, a callback's exception leaves spin_once, and a future completes spin_until_future_complete.
"""

from __future__ import annotations

import time

import pytest
import rclpy
from rcl_interfaces.msg import SetParametersResult
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64MultiArray, String

from ros_adapters import wait_set_executor
from ros_adapters.wait_set_executor import WaitSetExecutor


@pytest.fixture
def context():
    context = rclpy.Context()
    rclpy.init(context=context)
    yield context
    rclpy.try_shutdown(context=context)


def spin_until(executor, condition, timeout: float = 10.0) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, "timed out"
        executor.spin_once(timeout_sec=0.05)


def test_sim_time_timer_follows_clock_and_use_sim_time_toggles(context):
    executor = WaitSetExecutor(context=context)
    node = rclpy.create_node("timed", context=context, parameter_overrides=[Parameter("use_sim_time", value=True)])
    clock_source = rclpy.create_node("clock_source", context=context)
    clock_publisher = clock_source.create_publisher(Clock, "/clock", 10)
    fired: list[int] = []
    node.create_timer(0.5, lambda: fired.append(node.get_clock().now().nanoseconds))
    executor.add_node(node)
    executor.add_node(clock_source)
    try:
        spin_until(executor, lambda: clock_publisher.get_subscription_count() > 0)
        for second in range(1, 4):  # 1 s, 2 s, 3 s of sim time: the 0.5 s timer fires at each
            message = Clock()
            message.clock.sec = second
            clock_publisher.publish(message)
            spin_until(executor, lambda second=second: node.get_clock().now().nanoseconds == second * 10**9)
            spin_until(executor, lambda second=second: fired and fired[-1] == second * 10**9)
        # use_sim_time off from a parameter callback destroys rclpy's /clock subscription in the spin
        clock_topics = [s for s in node.subscriptions if s.topic_name == "/clock"]
        assert len(clock_topics) == 1
        result = node.set_parameters([Parameter("use_sim_time", value=False)])[0]
        assert result.successful
        executor.spin_once(timeout_sec=0.05)  # the plan is rebuilt without it; no crash on the freed handle
        assert [s for s in node.subscriptions if s.topic_name == "/clock"] == []
        assert abs(node.get_clock().now().nanoseconds - time.time_ns()) < 5 * 10**9
    finally:
        executor.shutdown()
        node.destroy_node()
        clock_source.destroy_node()


def test_parameter_services_answer_through_the_executor(context):
    executor = WaitSetExecutor(context=context)
    node = rclpy.create_node("configured", context=context)
    node.declare_parameter("gain", 1.0)
    node.add_on_set_parameters_callback(
        lambda parameters: SetParametersResult(
            successful=all(p.value >= 0.0 for p in parameters if p.name == "gain"), reason="gain must be >= 0"
        )
    )
    executor.add_node(node)
    client_context = rclpy.Context()
    rclpy.init(context=client_context)
    client_node = rclpy.create_node("parameter_user", context=client_context)
    client = AsyncParameterClient(client_node, "configured")
    client_executor = SingleThreadedExecutor(context=client_context)  # rclpy's own, on the client side
    client_executor.add_node(client_node)
    try:
        deadline = time.monotonic() + 10.0
        while not client.services_are_ready():
            assert time.monotonic() < deadline
            executor.spin_once(timeout_sec=0.05)
            client_executor.spin_once(timeout_sec=0.0)

        def call(future):
            while not future.done():
                assert time.monotonic() < deadline + 20.0
                executor.spin_once(timeout_sec=0.01)
                client_executor.spin_once(timeout_sec=0.01)
            return future.result()

        assert call(client.set_parameters([Parameter("gain", value=2.5)])).results[0].successful
        assert node.get_parameter("gain").value == 2.5
        refused = call(client.set_parameters([Parameter("gain", value=-1.0)])).results[0]
        assert not refused.successful and refused.reason == "gain must be >= 0"
        assert call(client.get_parameters(["gain"])).values[0].double_value == 2.5
    finally:
        client_executor.shutdown()
        client_node.destroy_node()
        rclpy.shutdown(context=client_context)
        executor.shutdown()
        node.destroy_node()


def test_quiet_subscription_is_heard_in_a_busy_loop(context, monkeypatch):
    monkeypatch.setattr(wait_set_executor, "EVENT_PERIOD", 0.2)
    executor = WaitSetExecutor(context=context)
    node = rclpy.create_node("busy", context=context)
    heard: list[str] = []
    echoes = [0]
    node.create_subscription(String, "rare", lambda message: heard.append(message.data), 10)
    ping = node.create_publisher(Float64MultiArray, "ping", 10)

    def echo(message: Float64MultiArray) -> None:
        echoes[0] += 1
        ping.publish(message)

    node.create_subscription(Float64MultiArray, "ping", echo, 10)
    rare = node.create_publisher(String, "rare", 10)
    executor.add_node(node)
    try:
        spin_until(executor, lambda: ping.get_subscription_count() > 0 and rare.get_subscription_count() > 0)
        ping.publish(Float64MultiArray())  # a ping-pong keeps the loop busy from now on
        start = time.monotonic()
        spin_until(executor, lambda: time.monotonic() - start > 0.5)  # > EVENT_PERIOD: "rare" is quiet
        assert executor._plan.quiet, "the rare subscription left the hot wait set"
        rare.publish(String(data="once"))
        spin_until(executor, lambda: heard == ["once"], timeout=5.0)
        assert echoes[0] > 10
    finally:
        executor.shutdown()
        node.destroy_node()


def test_callback_exception_leaves_spin_once_and_futures_complete(context):
    executor = WaitSetExecutor(context=context)
    node = rclpy.create_node("failing", context=context)
    publisher = node.create_publisher(String, "fail", 10)

    def fail(message: String) -> None:
        raise RuntimeError(message.data)

    node.create_subscription(String, "fail", fail, 10)
    executor.add_node(node)
    try:
        spin_until(executor, lambda: publisher.get_subscription_count() > 0)
        publisher.publish(String(data="boom"))
        with pytest.raises(RuntimeError, match="boom"):
            spin_until(executor, lambda: False, timeout=10.0)
        future = rclpy.task.Future(executor=executor)
        node.create_timer(0.05, lambda: future.done() or future.set_result(7), clock=rclpy.clock.Clock())
        executor.spin_until_future_complete(future, timeout_sec=10.0)
        assert future.result() == 7
    finally:
        executor.shutdown()
        node.destroy_node()


def test_a_removed_node_can_be_destroyed_while_the_executor_spins_on(context):
    executor = WaitSetExecutor(context=context)
    leaving = rclpy.create_node("leaving", context=context)
    staying = rclpy.create_node("staying", context=context)
    heard: list[str] = []
    leaving.create_subscription(String, "topic", lambda message: None, 10)
    staying.create_subscription(String, "topic", lambda message: heard.append(message.data), 10)
    publisher = staying.create_publisher(String, "topic", 10)
    executor.add_node(leaving)
    executor.add_node(staying)
    try:
        spin_until(executor, lambda: publisher.get_subscription_count() == 2)
        executor.spin_once(timeout_sec=0.05)  # a plan holding both nodes' entities
        executor.remove_node(leaving)
        leaving.destroy_node()  # finalized now: the executor let go of its entities
        publisher.publish(String(data="after"))
        spin_until(executor, lambda: heard == ["after"])
    finally:
        executor.shutdown()
        staying.destroy_node()
