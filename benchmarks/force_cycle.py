"""The force-controlled cycles beside the plain one (KR5, core, no ROS; notes 001).

Each row times one controller cycle as the node runs it per joint_states, after
`Kinematics.update(q)` (untimed): the plain ControllerStep on the velocity interface, and
ForceControlledStep with admittance, hybrid (both shaping the pose reference, then the same
step), impedance (tau = J^T (K x~ + D x~' - f_ref) + g(q) on the effort interface) and the shaped
impedance (operational space, Lambda from crba, Jdot qd, C qd + g, with a force loop on z). A
sensor wrench in tool0's axes and a wrench reference in base_link's come with every cycle.
Configurations are random within the joint limits; each cycle timed alone, gc off.

Run alone: python -m benchmarks.force_cycle
"""

from __future__ import annotations

from typing import Any

import numpy as np

import benchmarks  # noqa: F401 - isolates ROS before anything starts it
from benchmarks.control_cycle import COLUMNS, measure, random_configurations
from benchmarks.report import render
from control_core.control.control_functions import LinearControl
from control_core.control.control_law import KinematicControlLaw
from control_core.control.controller_step import ControllerStep
from control_core.control.force_control import Admittance, ForcePI, Impedance, ReferenceShaping
from control_core.control.force_step import ForceControlledStep, FrameWrench
from control_core.control.joint_control import ComputedTorqueControl
from control_core.control.outputs import EffortOutput, VelocityOutput
from control_core.model.dynamics import RigidBodyDynamics
from control_core.model.robot_model import Kinematics, RobotModel
from control_core.references.pose_reference import PoseReference
from control_core.tasks import PoseTask

CYCLES = 10_000
WARMUP = 1_000
DT = 0.01


def run() -> dict[str, Any]:
    robot = RobotModel.shipped("kuka_kr5")
    tool, base = robot.frame_id("tool0"), robot.frame_id("base_link")
    kinematics = Kinematics(robot)
    reference = PoseReference(np.array([0.5, 0.1, 0.4]), np.eye(3))
    measured = FrameWrench(tool, np.array([1.0, -2.0, 10.0, 0.1, 0.0, 0.0]))
    desired = FrameWrench(base, np.array([0.0, 0.0, 10.0, 0.0, 0.0, 0.0]))
    configurations = list(random_configurations(robot, CYCLES))
    velocity = np.zeros(robot.nq)

    def law() -> KinematicControlLaw:
        return KinematicControlLaw(PoseTask(robot, "tool0"), LinearControl(20.0))

    plain = ControllerStep(law(), VelocityOutput(DT))
    axes = [True] * 6
    admittance = ForceControlledStep(
        ControllerStep(law(), VelocityOutput(DT)),
        tool,
        shaping=ReferenceShaping(Admittance([5.0] * 6, [1.0] * 6, [500.0] * 6, axes, DT), tool, base),
    )
    hybrid = ForceControlledStep(
        ControllerStep(law(), VelocityOutput(DT)),
        tool,
        shaping=ReferenceShaping(
            ForcePI([2e-3] * 6, [1e-2] * 6, [False, False, True, False, False, False], DT), tool, base
        ),
    )
    dynamics = RigidBodyDynamics(robot)
    impedance = ForceControlledStep(
        ControllerStep(law(), EffortOutput(DT, ComputedTorqueControl(dynamics, 400.0, 40.0))),
        tool,
        impedance=Impedance(dynamics, tool, base, [500.0] * 3 + [5.0] * 3, [20.0] * 3 + [0.2] * 3),
    )
    shaped = ForceControlledStep(
        ControllerStep(law(), EffortOutput(DT, ComputedTorqueControl(dynamics, 400.0, 40.0))),
        tool,
        impedance=Impedance(
            dynamics,
            tool,
            base,
            [2e4] * 3 + [200.0] * 3,
            [632.5] * 3 + [20.0] * 3,
            [5.0] * 3 + [0.5] * 3,
            ReferenceShaping(
                ForcePI([2e-3] * 6, [1e-2] * 6, [False, False, True, False, False, False], DT), tool, base
            ),
        ),
    )
    rows = [
        measure(
            "plain ControllerStep.compute (velocity)",
            lambda _: plain.compute(kinematics, reference, 0.0),
            configurations,
            WARMUP,
            kinematics.update,
        ),
        measure(
            "admittance ForceControlledStep.compute",
            lambda _: admittance.compute(kinematics, reference, 0.0, None, measured, desired),
            configurations,
            WARMUP,
            kinematics.update,
        ),
        measure(
            "hybrid ForceControlledStep.compute",
            lambda _: hybrid.compute(kinematics, reference, 0.0, None, measured, desired),
            configurations,
            WARMUP,
            kinematics.update,
        ),
        measure(
            "impedance ForceControlledStep.compute (effort)",
            lambda _: impedance.compute(kinematics, reference, 0.0, velocity, measured, desired),
            configurations,
            WARMUP,
            kinematics.update,
        ),
        measure(
            "shaped impedance + force loop ForceControlledStep.compute (effort)",
            lambda _: shaped.compute(kinematics, reference, 0.0, velocity, measured, desired),
            configurations,
            WARMUP,
            kinematics.update,
        ),
    ]
    return {
        "name": "force_cycle",
        "title": "force-controlled cycles beside the plain one: KR5, core, after Kinematics.update (untimed)",
        "columns": COLUMNS,
        "rows": rows,
        "targets": [],
        "notes": [f"{CYCLES} cycles each after {WARMUP} warm-up, random q within the limits, gc off while timing."],
    }


def main() -> int:
    print(render(run()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
