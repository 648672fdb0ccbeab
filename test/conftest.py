"""Test harness: DDS on localhost and a ROS domain of this run's own, rclpy contexts, graphs.

The isolation is set at import, before any test starts rclpy or a process, so every node
and every executable a test starts inherits it.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from graph_tools.isolation import isolate_ros

DOMAIN_ID = isolate_ros()  # sets ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and ROS_DOMAIN_ID

from graph import Graph  # noqa: E402


@pytest.fixture
def graph():
    """An rclpy Context with one EventsExecutor; nodes added to it are spun by `graph.spin_until`."""
    with Graph() as running:
        yield running
