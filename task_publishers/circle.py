"""circle_publisher: a circle at constant speed with a fixed orientation (Example 2)."""

from __future__ import annotations

from typing import Any

import numpy as np

from control_core.references.trajectories import Circle
from ros_adapters.node_support import ParameterSpec, run_node
from task_publishers.reference_publisher import (
    ReferencePublisherNode,
    fixed_rotation,
    planar_curve_parameters,
    vector,
)

PARAMETERS = (
    ParameterSpec("radius", 0.2, "R [m].", minimum=1e-6, maximum=100.0),
    *planar_curve_parameters(
        center_description="c [m], world coordinates.",
        angular_speed=float(np.pi / 2),
        angular_speed_description="w [rad/s].",
        plane_description="The world axes e_1, e_2 of s_d = c + R (cos e_1 + sin e_2).",
    ),
)


class CirclePublisherNode(ReferencePublisherNode):
    def __init__(self, **kwargs: Any) -> None:
        super().__init__("circle_publisher", PARAMETERS, **kwargs)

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
    return run_node(CirclePublisherNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
