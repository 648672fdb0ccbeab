"""Sampling-based joint-space planning with OMPL (notes 003: PRM, RRT, RRT*).

The configuration space is a compound OMPL space with one subspace per joint: SO2 for a
continuous joint (it wraps: -pi and pi are one angle), a bounded 1-D real space for a
limited joint. Every joint of the loaded URDFs is limited (pinocchio's continuous joints have
nq = 2, which RobotModel does not load), so joints are bounded unless named continuous: name
two_link_planar's joints (limits +-pi) to plan on the notes' torus; the robot then has to
wrap those joints to follow the path. Every subspace has weight 1, so the distance is the
sum of the joints' distances.

A configuration is valid when `CollisionChecker.is_free(q, padding)`: clearance >= margin +
padding, padding = (h / 2) sum_i R_i for the edge resolution h; a motion is valid when
`CollisionChecker.motion_is_free` accepts it (clearance-adaptive steps, no two checked points
more than h apart in a joint), so every motion OMPL accepts keeps the margin along its whole
length (control_core.planning.collision). The returned path is checked once more, edge by
edge, before it is handed out: a path that fails is reported as no path, never returned.

Planners by name: PRM (its roadmap is kept and reused by the next queries: only the start and
goal are new), RRT, RRTConnect, RRTstar (with a path-length objective: PRM and
RRTstar stop at their first solution unless a cost threshold asks for a shorter path). Each query has a time limit [s];
the solution is simplified (OMPL's PathSimplifier: shortcuts and smoothing, within the same
validity) unless asked not to.

Paths are (k, n) arrays of waypoints, linear in between; continuous joints are unwrapped along
the path (consecutive waypoints differ by the short way round), so the path may leave
[-pi, pi) and ends at the goal's angle modulo 2 pi.
"""

from __future__ import annotations

import itertools
import math
import time
import weakref
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from control_core.planning.collision import CollisionChecker

ou.setLogLevel(ou.LogLevel.LOG_NONE)

PLANNERS = {"PRM": og.PRM, "RRT": og.RRT, "RRTConnect": og.RRTConnect, "RRTstar": og.RRTstar}
#: Default edge resolution h [rad]: the largest joint step between checked configurations.
DEFAULT_RESOLUTION = math.radians(0.25)
FULL_TURN = 2.0 * math.pi


class PlanningError(ValueError):
    """A planner that cannot be set up as asked (unknown name, bad resolution), with the reason."""


@dataclass(frozen=True)
class PlanningResult:
    """The answer to one query.

    Attributes:
        success: a collision-free path was found.
        path: (k, n) waypoints [rad or m], start to goal; (0, n) when there is none.
        reason: why there is no path ('' on success).
        planner: the planner's name. planning_time: [s] wall time of the query, simplification included.
    """

    success: bool
    path: np.ndarray
    reason: str
    planner: str
    planning_time: float = 0.0

    def __repr__(self) -> str:
        verdict = f"{len(self.path)} waypoints" if self.success else f"no path: {self.reason}"
        return f"PlanningResult({self.planner}, {verdict}, {self.planning_time * 1e3:.1f} ms)"


@dataclass(frozen=True)
class Graph:
    """A planner's roadmap or tree: vertices (m, n) and edges as index pairs (for pictures)."""

    vertices: np.ndarray
    edges: list[tuple[int, int]] = field(default_factory=list)


class JointSpacePlanner:
    """One robot in one world, one OMPL planner, many queries.

    Args:
        checker: the robot, the world and the margin.
        planner: one of PLANNERS.
        resolution: h [rad or m], the edge resolution.
        continuous_joints: names of the joints that wrap (SO2), e.g. two_link_planar's joint_1
            and joint_2 for the notes' torus; the others are bounded by their limits.
        simplify: simplify each solution.
        cost_threshold: PRM and RRTstar keep improving until the path length (the sum of the
            joints' distances) is at most this, or the time limit passes (default inf: they stop
            at the first solution, as RRT and RRTConnect always do).
        seed: OMPL's random seed, set once per process before the first planner (None: OMPL's own).
    """

    def __init__(
        self,
        checker: CollisionChecker,
        planner: str = "RRTConnect",
        resolution: float = DEFAULT_RESOLUTION,
        continuous_joints: Sequence[str] = (),
        simplify: bool = True,
        cost_threshold: float = math.inf,
        seed: int | None = None,
    ) -> None:
        if planner not in PLANNERS:
            raise PlanningError(f"unknown planner '{planner}'; the planners are {', '.join(PLANNERS)}")
        if not (math.isfinite(resolution) and resolution > 0.0):
            raise PlanningError(f"resolution must be a finite joint step > 0, got {resolution}")
        robot = checker.robot
        unknown = sorted(set(continuous_joints) - set(robot.joint_names))
        if unknown:
            raise PlanningError(f"robot '{robot.name}' has no joint(s) {', '.join(unknown)}")
        if seed is not None:
            ou.RNG.setSeed(seed)
        self.checker, self.name, self.resolution, self.simplify = checker, planner, float(resolution), simplify
        self.continuous = np.array([name in continuous_joints for name in robot.joint_names])
        self.padding = checker.edge_padding(self.resolution)
        self.space = self._space()
        self.setup = og.SimpleSetup(self.space)
        # OMPL keeps the checkers; they hold this planner weakly, so no cycle runs through C++
        this = weakref.ref(self)
        self.setup.setStateValidityChecker(lambda state: this()._state_is_valid(state))
        information = self.setup.getSpaceInformation()
        information.setMotionValidator(_ClearanceMotionValidator(information, this))
        self.planner = PLANNERS[planner](information)
        self.setup.setPlanner(self.planner)
        objective = ob.PathLengthOptimizationObjective(information)
        objective.setCostThreshold(ob.Cost(cost_threshold))
        self.setup.setOptimizationObjective(objective)
        self._start, self._goal = self.space.allocState(), self.space.allocState()

    def _space(self) -> ob.CompoundStateSpace:
        robot = self.checker.robot
        space = ob.CompoundStateSpace()
        for index, continuous in enumerate(self.continuous):
            if continuous:
                space.addSubspace(ob.SO2StateSpace(), 1.0)
                continue
            joint = ob.RealVectorStateSpace(1)
            bounds = ob.RealVectorBounds(1)
            bounds.setLow(float(robot.lower[index]))
            bounds.setHigh(float(robot.upper[index]))
            joint.setBounds(bounds)
            space.addSubspace(joint, 1.0)
        return space

    def _to_q(self, state: ob.State) -> np.ndarray:
        return np.array(
            [state[i].value if wraps else state[i][0] for i, wraps in enumerate(self.continuous)], dtype=float
        )

    def _assign(self, state: ob.State, q: np.ndarray) -> None:
        for i, wraps in enumerate(self.continuous):
            if wraps:
                state[i].value = float((q[i] + math.pi) % FULL_TURN - math.pi)
            else:
                state[i][0] = float(q[i])

    def _state_is_valid(self, state: ob.State) -> bool:
        return self.checker.is_free(self._to_q(state), self.padding)

    def motion_is_valid(self, q_a: np.ndarray, q_b: np.ndarray) -> bool:
        """The motion from q_a to q_b (continuous joints the short way round) keeps the margin."""
        delta = np.where(self.continuous, (q_b - q_a + math.pi) % FULL_TURN - math.pi, q_b - q_a)
        return self.checker.motion_is_free(q_a, q_a + delta, self.resolution)

    def problem_with(self, q: np.ndarray, what: str) -> str:
        """Why q cannot be a start or goal ('' if it can): shape, finiteness, limits, clearance."""
        robot = self.checker.robot
        if q.shape != (robot.nq,):
            return f"{what} has {q.size} values, robot '{robot.name}' has {robot.nq} joints"
        if not np.all(np.isfinite(q)):
            return f"{what} is not finite: {q.tolist()}"
        bounded = ~self.continuous
        outside = [
            f"{robot.joint_names[i]} = {q[i]:.4g}"
            for i in np.flatnonzero(bounded & ((q < robot.lower) | (q > robot.upper)))
        ]
        if outside:
            return f"{what} is outside the joint limits: {', '.join(outside)}"
        if not self.checker.is_free(q, self.padding):
            body, item, distance = self.checker.closest_pair(q)
            required = self.checker.margin + self.padding
            return (
                f"{what} is in collision: {body} is {distance:.4g} m from '{item}', "
                f"less than the margin + edge padding {required:.4g} m"
            )
        return ""

    def plan(self, start: np.ndarray, goal: np.ndarray, time_limit: float = 1.0) -> PlanningResult:
        """A collision-free path from start to goal found within time_limit [s], or the reason there is none."""
        started = time.perf_counter()
        start, goal = np.asarray(start, float).ravel(), np.asarray(goal, float).ravel()
        for q, what in ((start, "the start"), (goal, "the goal")):
            problem = self.problem_with(q, what)
            if problem:
                return self._no_path(problem, started)
        if not (math.isfinite(time_limit) and time_limit > 0.0):
            return self._no_path(f"the time limit must be > 0 s, got {time_limit}", started)
        if self.name == "PRM":
            self.planner.clearQuery()  # keeps the roadmap
        else:
            self.setup.clear()  # a new tree from the new start
        self._assign(self._start, start)
        self._assign(self._goal, goal)
        self.setup.setStartAndGoalStates(self._start, self._goal)
        status = self.setup.solve(time_limit)
        if status.getStatus() != ob.PlannerStatus.EXACT_SOLUTION:
            reason = (
                f"no path found within {time_limit:g} s (OMPL: {status.asString()}); "
                "sampling cannot prove there is none"
            )
            return self._no_path(reason, started)
        if self.simplify:
            self.setup.simplifySolution()
        path = self._unwrapped([self._to_q(s) for s in self.setup.getSolutionPath().getStates()], start)
        for a, b in itertools.pairwise(path):
            if not self.motion_is_valid(a, b):
                return self._no_path("the solution failed the final edge check", started)
        return PlanningResult(True, path, "", self.name, time.perf_counter() - started)

    def _unwrapped(self, waypoints: list[np.ndarray], start: np.ndarray) -> np.ndarray:
        path = np.array(waypoints)
        path[0] = start
        for i in np.flatnonzero(self.continuous):
            steps = np.diff(path[:, i])
            path[1:, i] = start[i] + np.cumsum((steps + math.pi) % FULL_TURN - math.pi)
        return path

    def _no_path(self, reason: str, started: float) -> PlanningResult:
        empty = np.zeros((0, self.checker.robot.nq))
        return PlanningResult(False, empty, reason, self.name, time.perf_counter() - started)

    def grow_roadmap(self, seconds: float) -> int:
        """PRM only: sample and connect milestones for `seconds` [s] before any query (later
        queries reuse them); the number of milestones after."""
        if self.name != "PRM":
            raise PlanningError(f"only PRM keeps a roadmap to grow, this planner is {self.name}")
        self.setup.setup()
        self.planner.growRoadmap(float(seconds))
        return self.planner.milestoneCount()

    def graph(self) -> Graph:
        """The planner's current roadmap (PRM) or tree (the RRTs), continuous joints in [-pi, pi)."""
        data = ob.PlannerData(self.setup.getSpaceInformation())
        self.planner.getPlannerData(data)
        vertices = np.array([self._to_q(data.getVertex(i).getState()) for i in range(data.numVertices())])
        edges = [(i, j) for i in range(data.numVertices()) for j in data.getEdges(i)]
        return Graph(vertices.reshape(-1, self.checker.robot.nq), edges)


class _ClearanceMotionValidator(ob.MotionValidator):
    """OMPL's motion check through `JointSpacePlanner.motion_is_valid`."""

    def __init__(self, information: ob.SpaceInformation, planner: weakref.ref[JointSpacePlanner]) -> None:
        super().__init__(information)
        self._planner = planner

    def checkMotion(self, start: ob.State, end: ob.State) -> bool:
        planner = self._planner()
        return planner.motion_is_valid(planner._to_q(start), planner._to_q(end))
