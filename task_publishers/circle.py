"""circle_publisher: a circle at constant speed with a fixed orientation (Example 2)."""

from __future__ import annotations

from typing import Any

import numpy as np

from kinematic_control.node_support import ParameterSpec, run_node
from task_publishers.reference_publisher import ReferencePublisherNode, vector
from task_publishers.trajectories import PLANES, Circle, rotation_with_z_along

PARAMETERS = (
    ParameterSpec("radius", 0.2, "R [m].", minimum=1e-6, maximum=100.0),
    ParameterSpec("center", [0.0, 0.6, 0.6], "c [m], world coordinates."),
    ParameterSpec("angular_speed", float(np.pi / 2), "w [rad/s].", minimum=-1e3, maximum=1e3),
    ParameterSpec("plane", "xz", "The world axes e_1, e_2 of s_d = c + R (cos e_1 + sin e_2).", choices=PLANES),
    ParameterSpec("phase", 0.0, "phi [rad] at t = 0.", minimum=-1e3, maximum=1e3),
    ParameterSpec("fixed_axis", [0.0, 1.0, 0.0], "The direction of the reference frame's z axis (constant)."),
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
            rotation_with_z_along(vector(values["fixed_axis"], "fixed_axis")),
            values["phase"],
        )


def main(args: list[str] | None = None) -> int:
    return run_node(CirclePublisherNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
