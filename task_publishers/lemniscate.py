"""lemniscate_publisher: a figure eight (lemniscate of Gerono) with a fixed orientation."""

from __future__ import annotations

from typing import Any

import numpy as np

from kinematic_control.node_support import ParameterSpec, run_node
from task_publishers.reference_publisher import ReferencePublisherNode, vector
from task_publishers.trajectories import PLANES, Lemniscate, rotation_with_z_along

PARAMETERS = (
    ParameterSpec("size", 0.2, "a [m]: each lobe is a wide, a / 2 high.", minimum=1e-6, maximum=100.0),
    ParameterSpec("center", [0.0, 0.6, 0.6], "c [m], world coordinates: where the curve crosses itself."),
    ParameterSpec("angular_speed", float(np.pi / 4), "w [rad/s], a figure per 2 pi / w s.", minimum=-1e3, maximum=1e3),
    ParameterSpec(
        "plane", "xz", "The world axes e_1, e_2 of s_d = c + a sin(wt) e_1 + (a/2) sin(2wt) e_2.", choices=PLANES
    ),
    ParameterSpec("phase", 0.0, "phi [rad] at t = 0.", minimum=-1e3, maximum=1e3),
    ParameterSpec("fixed_axis", [0.0, 1.0, 0.0], "The direction of the reference frame's z axis (constant)."),
)


class LemniscatePublisherNode(ReferencePublisherNode):
    def __init__(self, **kwargs: Any) -> None:
        super().__init__("lemniscate_publisher", PARAMETERS, **kwargs)

    def configure(self, values: dict[str, Any]) -> None:
        self.trajectory = Lemniscate(
            vector(values["center"], "center"),
            values["size"],
            values["angular_speed"],
            values["plane"],
            rotation_with_z_along(vector(values["fixed_axis"], "fixed_axis")),
            values["phase"],
        )


def main(args: list[str] | None = None) -> int:
    return run_node(LemniscatePublisherNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
