"""The main loop every executable shares: one EventsExecutor spinning a set of nodes until
shutdown (SIGINT, SIGTERM) or until every node has finished, then clean-up.

run_node spins one node with it, node_container (graph_tools/container.py) several.
"""

from __future__ import annotations

import gc
import sys
import time
from collections.abc import Sequence

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node


def spin_nodes(nodes: Sequence[Node]) -> int:
    """Spin `nodes` on one EventsExecutor in the default context; destroy them and shut rclpy down.

    A node that ends by itself sets `finished`; the loop ends when all have (their last
    messages get half a second to reach reliable subscribers). A node whose work can break
    for good names the exceptions in `fatal_errors`: one of them ends the loop with the
    error printed in one line and returns 2. Otherwise returns 0.
    """
    executor = EventsExecutor()
    for node in nodes:
        executor.add_node(node)
    gc.freeze()  # the start-up objects are long-lived; keep the collector off them
    fatal_errors = tuple(error for node in nodes for error in getattr(node, "fatal_errors", ()))
    code = 0
    try:
        # EventsExecutor.spin() with no timeout never wakes in this rclpy (7.1.6), not even
        # for timers or SIGINT; spin_once with a finite timeout does.
        while rclpy.ok() and not all(getattr(node, "finished", False) for node in nodes):
            executor.spin_once(timeout_sec=0.1)
        linger = time.monotonic() + 0.5
        while rclpy.ok() and time.monotonic() < linger:
            executor.spin_once(timeout_sec=0.05)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except fatal_errors as error:
        print(f"error: {error}", file=sys.stderr)
        code = 2
    except Exception:
        # A callback that was publishing when a signal shut the context down fails on the
        # dead context (RCLError, or pybind11's RuntimeError); that is the shutdown, not a fault.
        if not _shutting_down():
            raise
    finally:
        executor.shutdown()
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
    return code


#: How long a failure in the spin may precede the context's shutdown and still count as caused by it.
SHUTDOWN_GRACE = 0.5  # [s]


def _shutting_down() -> bool:
    """True when the default context is shut down, or is within SHUTDOWN_GRACE.

    rclpy's signal handler wakes the executor and shuts the contexts down one after the other,
    so an executor can fail on the half-destroyed entities (seen: pybind11's "Unable to convert
    call argument") while rclpy.ok() still holds for a moment; the signal's own
    KeyboardInterrupt may then come here too.
    """
    deadline = time.monotonic() + SHUTDOWN_GRACE
    try:
        while rclpy.ok():
            if time.monotonic() > deadline:
                return False
            time.sleep(0.01)
    except KeyboardInterrupt:
        pass
    return True
