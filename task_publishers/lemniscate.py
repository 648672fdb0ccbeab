"""lemniscate_publisher: a figure eight (lemniscate of Gerono) with a fixed orientation."""

from __future__ import annotations

from typing import Any

import numpy as np

from control_core.references.trajectories import Lemniscate
from ros_adapters.node_support import ParameterSpec, run_node
from task_publishers.reference_publisher import (
    ReferencePublisherNode,
    fixed_rotation,
    planar_curve_parameters,
    vector,
)

PARAMETERS = (
    ParameterSpec("size", 0.2, "a [m]: each lobe is a wide, a / 2 high.", minimum=1e-6, maximum=100.0),
    *planar_curve_parameters(
        center_description="c [m], world coordinates: where the curve crosses itself.",
        angular_speed=float(np.pi / 4),
        angular_speed_description="w [rad/s], a figure per 2 pi / w s.",
        plane_description="The world axes e_1, e_2 of s_d = c + a sin(wt) e_1 + (a/2) sin(2wt) e_2.",
    ),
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
            fixed_rotation(values),
            values["phase"],
        )


def main(args: list[str] | None = None) -> int:
    return run_node(LemniscatePublisherNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
