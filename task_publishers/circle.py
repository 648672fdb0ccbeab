"""circle_publisher: a circle at constant speed with a fixed orientation (Example 2)."""

from __future__ import annotations

from typing import Any

from control_core.references.trajectories import Circle
from ros_adapters.node_support import run_node
from task_publishers.parameters import CIRCLE, CIRCLE_PARAMETERS
from task_publishers.reference_publisher import (
    ReferencePublisherNode,
    fixed_rotation,
    vector,
)


class CirclePublisherNode(ReferencePublisherNode):
    def __init__(self, **kwargs: Any) -> None:
        super().__init__("circle_publisher", CIRCLE_PARAMETERS, **kwargs)

    def configure(self, values: dict[str, Any]) -> None:
        self.trajectory = Circle(
            values["radius"],
            vector(values["center"], "center"),
            values["angular_speed"],
            values["plane"],
            fixed_rotation(values),
            values["phase"],
        )


def main(args: list[str] | None = None) -> int:
    return run_node(CirclePublisherNode, args, CIRCLE)


if __name__ == "__main__":
    raise SystemExit(main())
