"""In-process graphs: one rclpy Context, one executor, nodes added to it, bounded waits."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import rclpy
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter


def parameters(**values: Any) -> list[Parameter]:
    """parameter_overrides for a node from keyword arguments."""
    return [Parameter(name, value=value) for name, value in values.items()]


class Graph:
    """A launch-free graph in this process. Use as a context manager."""

    def __init__(self) -> None:
        self.context = rclpy.Context()
        self.nodes: list[Node] = []

    def __enter__(self) -> Graph:
        rclpy.init(context=self.context)
        self.executor = EventsExecutor(context=self.context)
        return self

    def __exit__(self, *exc: object) -> None:
        self.executor.shutdown()
        for node in self.nodes:
            node.destroy_node()
        rclpy.shutdown(context=self.context)

    def add(self, node_class: Callable[..., Node], **parameter_values: Any) -> Node:
        """Build a node in this graph's context with these parameters, and spin it."""
        node = node_class(context=self.context, parameter_overrides=parameters(**parameter_values))
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def node(self, name: str) -> Node:
        """A bare node for the test's own publishers and subscriptions."""
        node = rclpy.create_node(name, context=self.context)
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def spin_until(self, condition: Callable[[], bool], timeout: float, what: str) -> float:
        """Spin until condition() holds; fail with `what` after `timeout` seconds. Returns the wait."""
        start = time.monotonic()
        while not condition():
            if time.monotonic() - start > timeout:
                raise AssertionError(f"timed out after {timeout} s waiting for {what}")
            self.executor.spin_once(timeout_sec=0.05)
        return time.monotonic() - start

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=min(0.05, max(end - time.monotonic(), 0.0)))
