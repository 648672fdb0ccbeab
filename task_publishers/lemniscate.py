"""lemniscate_publisher: a figure eight (lemniscate of Gerono) with a fixed orientation."""

from __future__ import annotations

from typing import Any

from control_core.references.trajectories import Lemniscate
from ros_adapters.node_support import run_node
from task_publishers.parameters import LEMNISCATE, LEMNISCATE_PARAMETERS
from task_publishers.reference_publisher import (
    ReferencePublisherNode,
    fixed_rotation,
    vector,
)


class LemniscatePublisherNode(ReferencePublisherNode):
    def __init__(self, **kwargs: Any) -> None:
        super().__init__("lemniscate_publisher", LEMNISCATE_PARAMETERS, **kwargs)

    def configure(self, values: dict[str, Any]) -> None:
        self.trajectory = Lemniscate(
            vector(values["center"], "center"),
            values["size"],
            values["angular_speed"],
            values["plane"],
            fixed_rotation(values),
            values["phase"],
        )


def main(args: list[str] | None = None) -> int:
    return run_node(LemniscatePublisherNode, args, LEMNISCATE)


if __name__ == "__main__":
    raise SystemExit(main())
