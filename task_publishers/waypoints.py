"""waypoints_publisher: poses at given times joined by minimum-jerk segments, the last one held.

Parameters give the waypoints as flat lists: `times` [t_1, t_2, ...] [s], strictly increasing,
`positions` [x_1, y_1, z_1, x_2, ...] [m] and `orientations_rpy` [roll_1, pitch_1, yaw_1, ...]
[rad] (empty: every waypoint with the identity orientation). Times count from the first
sample published.
"""

from __future__ import annotations

from typing import Any

import pinocchio as pin

from control_core.references.trajectories import Waypoints
from ros_adapters.node_support import run_node
from task_publishers.parameters import WAYPOINTS, WAYPOINTS_PARAMETERS
from task_publishers.reference_publisher import ReferencePublisherNode, timed_waypoints, vectors


class WaypointsPublisherNode(ReferencePublisherNode):
    def __init__(self, **kwargs: Any) -> None:
        super().__init__("waypoints_publisher", WAYPOINTS_PARAMETERS, **kwargs)

    def configure(self, values: dict[str, Any]) -> None:
        times = list(values["times"])
        positions = vectors(values["positions"], "positions")
        if values["orientations_rpy"]:
            rotations = [pin.rpy.rpyToMatrix(rpy) for rpy in vectors(values["orientations_rpy"], "orientations_rpy")]
        else:
            rotations = [pin.rpy.rpyToMatrix(0.0, 0.0, 0.0)] * len(positions)
        self.trajectory = Waypoints(timed_waypoints(times, {"positions": positions, "orientations_rpy": rotations}))


def main(args: list[str] | None = None) -> int:
    return run_node(WaypointsPublisherNode, args, WAYPOINTS)


if __name__ == "__main__":
    raise SystemExit(main())
