"""The notes' Examples 1 and 2 (000) as parameter sets, runnable in the core or as a graph.

Each example names the parameters the three nodes take (robot_sim, kinematic_controller,
a task publisher). `run_in_core` runs the same thing with no ROS: the controller is built by
`build_controller`, the function the node's configure calls, from the node's full parameter
set (every ParameterSpec's default in kinematic_controller/parameters.py, overridden by the
example's values), so the graph and
the core cannot drift apart. This module is a tool: it reads the node's parameter table,
which the ground (control_core) may not import.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from control_core.closed_loop import ClosedLoopRun, run_closed_loop
from control_core.control.assembly import build_controller
from control_core.control.controller_step import ControllerStep
from control_core.inverse_kinematics import InverseKinematics
from control_core.metrics import settling_time
from control_core.model.dynamics import RigidBodyDynamics
from control_core.model.robot_model import Kinematics, RobotModel
from control_core.references.pose_reference import PoseReference
from control_core.references.trajectories import Circle, ConstantPose, Trajectory, offset_pose
from control_core.simulation.simulator import SimulatedRobot
from kinematic_controller.parameters import DEFAULTS as CONTROLLER_DEFAULTS
from robot_sim.parameters import PARAMETERS as SIM_PARAMETERS
from ros_adapters.messages import reference_points_message, reference_samples
from ros_adapters.node_support import load_robot

LINEAR = {"control_function": "linear", "gain": 2.0}
SATURATED = {"control_function": "saturated", "saturation": 0.25, "tolerance": 0.01}


@dataclass(frozen=True)
class Example:
    """One of the notes' runs: the nodes' parameters and the number of 0.01 s cycles."""

    name: str
    cycles: int
    controller: dict[str, Any]
    publisher: str  # the task publisher's executable
    publisher_parameters: dict[str, Any]
    sim: dict[str, Any] = field(default_factory=lambda: {"robot": "kuka_kr5", "dt": 0.01})


def _example_1(name: str, control: dict[str, Any]) -> Example:
    return Example(
        name,
        600,
        {"robot": "kuka_kr5", "task": "pose", **control},
        "constant_pose_publisher",
        {"robot": "kuka_kr5", "relative_to_start": True, "position": [-0.3, 0.2, -0.3]},
    )


def _example_2(name: str, control: dict[str, Any]) -> Example:
    return Example(
        name,
        1200,
        {"robot": "kuka_kr5", "task": "position_and_axis", "aligned_axis": "z", **control},
        "circle_publisher",
        {
            "radius": 0.2,
            "center": [0.0, 0.6, 0.6],
            "angular_speed": float(np.pi / 2),
            "plane": "xz",
            "fixed_axis": [0.0, 1.0, 0.0],
        },
    )


EXAMPLES = {
    example.name: example
    for example in (
        _example_1("example1_linear", LINEAR),
        _example_1("example1_saturated", SATURATED),
        _example_2("example2_linear", LINEAR),
        _example_2("example2_saturated", SATURATED),
    )
}


def controller_values(overrides: dict[str, Any]) -> dict[str, Any]:
    """kinematic_controller's full parameter set: every default, overridden by `overrides`.

    A task stack (`tasks`) is not supported here: its `<name>.*` parameters are the node's.
    """
    if overrides.get("tasks"):
        raise ValueError("controller_values does not build task stacks; run the node for `tasks`")
    unknown = sorted(set(overrides) - set(CONTROLLER_DEFAULTS))
    if unknown:
        raise ValueError(f"kinematic_controller has no parameters {unknown}")
    return {**CONTROLLER_DEFAULTS, **overrides}


def controller_for(example: Example, robot: RobotModel, q0: np.ndarray) -> ControllerStep:
    """The step the example's kinematic_controller builds at its first state q0."""
    controller = build_controller(robot, controller_values(example.controller), q0)
    assert controller is not None  # only a task stack waits for its first state
    return controller


def trajectory_for(example: Example, robot: RobotModel, q0: np.ndarray) -> Trajectory:
    """The reference the example's task publisher streams, built from its parameters."""
    values = example.publisher_parameters
    if example.publisher == "constant_pose_publisher":
        rpy = np.asarray(values.get("orientation_rpy", [0.0, 0.0, 0.0]), dtype=float)
        if not values.get("relative_to_start"):
            return ConstantPose(np.asarray(values["position"], dtype=float), pin.rpy.rpyToMatrix(rpy))
        kinematics = Kinematics(robot)
        kinematics.update(q0)
        start = kinematics.pose(robot.frame_id(robot.default_end_effector))
        return offset_pose(start, values["position"], rpy)
    return Circle(values["radius"], values["center"], values["angular_speed"], values["plane"])


def as_carried(sample: PoseReference) -> PoseReference:
    """The sample as the controller receives it on `reference`: R_d becomes a quaternion and back."""
    return reference_samples(reference_points_message([(0, sample)], 0, "", ""))[0][1]


def _model(values: dict[str, Any]) -> RobotModel:
    """The robot a node's parameters name (robot, robot_description_file, robot_description)."""
    return load_robot({"robot": "kuka_kr5", "robot_description_file": "", "robot_description": "", **values})


def run_in_core(example: Example, enforce_limits: bool = False) -> ClosedLoopRun:
    """The example's run with no ROS: the notes' ideal integrator unless limits are enforced.

    The controller's output_interface (velocity, position or effort) is the sim interface
    commanded; the sim has robot_sim's dynamics (its `substeps`) for the effort interface.
    The reference goes through `as_carried`, as the graph's does, so a lockstep graph run
    gives these numbers to the bit."""
    robot = _model(example.controller)
    sim_values = {spec.name: spec.default for spec in SIM_PARAMETERS} | example.sim
    start = sim_values["initial_positions"]
    sim_robot = _model(sim_values)
    sim = SimulatedRobot(
        sim_robot,
        sim_values["dt"],
        np.asarray(start, dtype=float) if start else None,
        enforce_limits=enforce_limits,
        dynamics=RigidBodyDynamics(sim_robot, sim_values["substeps"]),
    )
    trajectory = trajectory_for(example, robot, sim.q)
    controller = controller_for(example, robot, sim.q)
    return run_closed_loop(controller, sim, lambda t: as_carried(trajectory.sample(t)), example.cycles)


def settle_time(run: ClosedLoopRun, tolerance: float = 1e-3) -> float | None:
    """The first t from which every |r_i| stays below tolerance, or None if it never does."""
    return settling_time(run.time, run.task_values, tolerance)


def example1_goal_positions(robot: RobotModel) -> np.ndarray:
    """The KR5 configuration at Example 1's goal pose (the start's tool pose moved by
    (-0.3, 0.2, -0.3) m), by inverse kinematics from the start: what a planner aims at."""
    example = EXAMPLES["example1_linear"]
    target = trajectory_for(example, robot, robot.initial_positions).sample(0.0)
    solution = InverseKinematics(robot, robot.default_end_effector, seed=1).solve(target, robot.initial_positions)
    if not solution.success:
        raise ValueError(f"Example 1's goal pose has no IK solution: {solution.reason}")
    return solution.positions
