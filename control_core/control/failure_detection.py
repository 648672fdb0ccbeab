"""When the control law fails: detect the stall, move at random for a while, then try again
(notes 000, "Analysis: Controller Fallibility").

The notes: dr/dt = -K r need not hold, because J_r u = F(r) - dr/dt may have no solution
and the damped pseudoinverse only finds the nearest one, so the controller can fail to
reach the task. "The simplest recommendation is to switch to a random movement of the
manipulator for a while and then run the controller again." A textbook case: a two-link
arm fully stretched at q = [0, 0] with the target on its own axis; the Jacobian's row along
the axis vanishes, J_r^T r = 0, and the damped law commands u = 0 for ever.

`StallDetector` says when the task error has stopped falling; `RecoveringLaw` wraps a law,
and when the detector fires it commands a short, smooth, random joint motion and then hands
back to the law. The motion must be large enough to leave the trap's basin: on the two-link
arm folded against joint 1's limit (test/test_failure_detection.py) a 0.25 rad move falls
back every time, a 3 rad one escapes within three tries (20 seeds).

The error measure is the Euclidean norm ||r||, not max |r_i|: for a constant reference and
the linear F(r) = -K r, d/dt ||r||^2 = 2 r^T J_r u = -2 K r^T J_r (J_r^T J_r + eps I)^{-1} J_r^T r
<= 0, so ||r|| never rises while the law works and "not falling" means "not working",
whereas a single component |r_i| (hence their maximum) may rise for a while on a perfectly
good run as the law trades one component against another.
"""

from __future__ import annotations

import math
from collections import deque
from typing import Literal, NamedTuple

import numpy as np

from control_core.control.control_functions import positive
from control_core.control.control_law import ControlStep, KinematicControlLaw
from control_core.model.robot_model import Kinematics
from control_core.references.pose_reference import PoseReference

#: How many state changes a RecoveringLaw remembers (a long run must not grow without bound).
TRANSITIONS_KEPT = 1000

State = Literal["tracking", "stalled", "recovering"]


class StallDetector:
    """Says when ||r|| has stopped falling for `window` seconds while above `tolerance`.

    The rule (an early-stopping "patience" rule). A mark (t_m, e_m) holds the error e = ||r||
    at the last time it made progress; each sample (t, e):

        e <= tolerance               converged: not stalled, the mark is cleared;
        no mark                      the mark is set to (t, e);
        e <= (1 - min_decrease) e_m  progress: the mark moves to (t, e);
        t - t_m >= window            stalled (until progress, convergence or `reset`).

    So the error must fall by the fraction `min_decrease` of its value at the mark within
    every `window` seconds; an error that stays put or rises is stalled `window` seconds
    after its last progress. The decrease is relative, as the task mixes units (metres
    and the dimensionless axis terms) and magnitudes: a linear F(r) = -K r that works cuts
    ||r|| by 1 - exp(-K window) in a window whatever its size (86 % for K = 2 1/s, 1 s).
    A saturated F falls at a constant rate A per component, so its relative decrease per
    window is about A window / ||r||: keep min_decrease below that at the largest error.
    For a moving reference, `tolerance` must be above the law's steady tracking error.

    Args:
        window: [s], > 0.
        min_decrease: the relative decrease asked for per window, in (0, 1).
        tolerance: on ||r|| [r's unit], > 0; at or below it the task is reached (converged
            is not stalled).
    """

    def __init__(self, window: float = 1.0, min_decrease: float = 0.05, tolerance: float = 1e-3) -> None:
        self.window = positive("window", window)
        if isinstance(min_decrease, bool) or not np.isfinite(min_decrease) or not 0.0 < min_decrease < 1.0:
            raise ValueError(f"min_decrease must be in (0, 1), got {min_decrease!r}")
        self.min_decrease = float(min_decrease)
        self.tolerance = positive("tolerance", tolerance)
        self.error = math.nan  # ||r|| at the last sample
        self.stalled = False
        self._mark_time: float | None = None
        self._mark_error = math.inf

    def update(self, t: float, r: np.ndarray) -> bool:
        """Take the sample r(t) (t [s], non-decreasing); True when the task is stalled."""
        error = float(np.linalg.norm(r))
        self.error = error
        if error <= self.tolerance:
            self._mark_time, self._mark_error = None, math.inf
            self.stalled = False
        elif self._mark_time is None or error <= (1.0 - self.min_decrease) * self._mark_error:
            self._mark_time, self._mark_error = float(t), error
            self.stalled = False
        elif t - self._mark_time >= self.window:
            self.stalled = True
        return self.stalled

    @property
    def stalled_since(self) -> float | None:
        """The time [s] of the last progress (the mark), None when converged or re-armed."""
        return self._mark_time

    def reset(self) -> None:
        """Re-arm: forget the mark; the next sample above the tolerance starts a new one."""
        self._mark_time, self._mark_error = None, math.inf
        self.stalled = False
        self.error = math.nan

    def __repr__(self) -> str:
        return (
            f"StallDetector(window={self.window} s, min_decrease={self.min_decrease}, "
            f"tolerance={self.tolerance}, stalled={self.stalled})"
        )


class Transition(NamedTuple):
    """A change of `RecoveringLaw.state`: at time t [s], to `state`, with the error ||r|| then."""

    time: float
    state: State
    error: float


class RecoveringLaw:
    """A control law that, when it stalls, moves the joints at random for a while and retries.

    Each cycle the wrapped law is evaluated (so r is always reported), and the state decides
    the command:

        'tracking'    the law's u; r goes to the detector; when it fires -> 'stalled';
        'stalled'     the one cycle of the detection: the random motion starts (its command
                      is 0 there, see below), next cycle -> 'recovering'. If `max_recoveries`
                      are spent, the state stays 'stalled' and the law's u is passed on (the
                      caller decides); r still goes to the detector, and when it reports
                      progress or convergence -> 'tracking';
        'recovering'  the random motion, until `motion_duration` seconds after the
                      detection; then the detector is re-armed and the law resumes ->
                      'tracking'.

    The random motion: a direction d drawn uniformly on the unit sphere of R^n and scaled
    so that max |d_i| = 1, with a sin^2 envelope,

        u(tau) = a * d * sin^2(pi tau / T),  0 <= tau <= T = motion_duration,
        a_i = min(amplitude, velocity_limit_i),

    which starts and ends at rest, is smooth, never exceeds the velocity limits, and moves
    joint i by a_i d_i T / 2. A joint whose move would end outside its position limits moves
    the other way (or is scaled down to fit), so recovery does not drive into a limit.

    Time is passed explicitly, `compute(kinematics, reference, t)`: the law is a function
    of (q, t), the control loop knows t, and cycles need not be evenly spaced (a wall-time
    loop's are not); a separate `tick(t)` would be a second call to keep in step. This is
    the one difference from `KinematicControlLaw.compute`.

    Args:
        law: the control law (anything with compute(kinematics, reference) -> ControlStep).
        detector: the stall detector (its window, min_decrease and tolerance).
        motion_duration: T [s], > 0.
        amplitude: a [rad/s or m/s], > 0, the peak speed of the fastest joint.
        seed: of the numpy Generator of the directions (None: from the OS).
        max_recoveries: give up after this many random motions (None: never).

    Attributes:
        state: 'tracking', 'stalled' or 'recovering'.
        stall_count: times the detector fired.
        recovery_count: random motions completed.
        transitions: the changes of state, in order (the latest TRANSITIONS_KEPT).
    """

    def __init__(
        self,
        law: KinematicControlLaw,
        detector: StallDetector,
        motion_duration: float = 0.5,
        amplitude: float = 1.0,
        seed: int | None = None,
        max_recoveries: int | None = None,
    ) -> None:
        self.law = law
        self.detector = detector
        self.motion_duration = positive("motion_duration", motion_duration)
        self.amplitude = positive("amplitude", amplitude)
        if max_recoveries is not None and (
            isinstance(max_recoveries, bool) or not isinstance(max_recoveries, int) or max_recoveries < 0
        ):
            raise ValueError(f"max_recoveries must be an integer >= 0 or None, got {max_recoveries!r}")
        self.max_recoveries = max_recoveries
        self._random = np.random.default_rng(seed)
        self.state: State = "tracking"
        self.stall_count = 0
        self.recovery_count = 0
        self.transitions: deque[Transition] = deque(maxlen=TRANSITIONS_KEPT)
        self._motion_start = 0.0
        self._motion_speed = np.zeros(0)  # a * d
        self._motion_pending = False  # stalled, the motion starts with the next cycle

    def compute(self, kinematics: Kinematics, reference: PoseReference, t: float) -> ControlStep:
        """u at the configuration `kinematics` was updated at, the reference sample and time t [s]."""
        step = self.law.compute(kinematics, reference)
        r = step.task_value
        if self.state == "recovering" and t - self._motion_start >= self.motion_duration:
            self.recovery_count += 1
            self.detector.reset()
            self._enter("tracking", t, r)
        elif self.state == "stalled":
            if self._motion_pending:
                self._motion_pending = False
                self._enter("recovering", t, r)
            elif not self.detector.update(t, r):  # recoveries spent, but the law is progressing again
                self._enter("tracking", t, r)
                return step  # the detector has this sample (updating again would change nothing)
        if self.state == "recovering":
            return ControlStep(self._motion(t), r)
        if self.state == "tracking" and self.detector.update(t, r):
            self.stall_count += 1
            self._enter("stalled", t, r)
            if self.max_recoveries is None or self.recovery_count < self.max_recoveries:
                self._start_motion(kinematics, t)
                return ControlStep(self._motion(t), r)
        return step

    def _enter(self, state: State, t: float, r: np.ndarray) -> None:
        self.state = state
        self.transitions.append(Transition(float(t), state, float(np.linalg.norm(r))))

    def _start_motion(self, kinematics: Kinematics, t: float) -> None:
        robot = kinematics.robot
        direction = self._random.standard_normal(robot.nq)
        direction /= np.max(np.abs(direction))
        speed = np.minimum(self.amplitude, robot.velocity_limit) * direction
        # Keep the end of the motion q + speed T / 2 within the position limits.
        travel = speed * (self.motion_duration / 2.0)
        end = kinematics.q + travel
        outside = (end < robot.lower) | (end > robot.upper)
        travel = np.where(outside, -travel, travel)
        fitted = np.clip(kinematics.q + travel, robot.lower, robot.upper) - kinematics.q
        self._motion_speed = fitted / (self.motion_duration / 2.0)
        self._motion_start = float(t)
        self._motion_pending = True

    def _motion(self, t: float) -> np.ndarray:
        return self._motion_speed * math.sin(math.pi * (t - self._motion_start) / self.motion_duration) ** 2

    def __repr__(self) -> str:
        return (
            f"RecoveringLaw({self.law!r}, {self.detector!r}, motion_duration={self.motion_duration} s, "
            f"amplitude={self.amplitude}, state={self.state!r}, stalls={self.stall_count}, "
            f"recoveries={self.recovery_count})"
        )
