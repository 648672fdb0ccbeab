"""Joint trajectories through timed knots, interpolated as joint_trajectory_controller's splines.

The degree follows what the knots carry (JTC's "splines" interpolation method):
- positions only: linear, q(tau) = q_k + (q_{k+1} - q_k) tau / T, constant velocity per segment;
- positions and velocities: cubic Hermite, matching q and dq/dt at both ends;
- positions, velocities and accelerations: quintic, matching q, dq/dt and d2q/dt2 at both ends;
with T = t_{k+1} - t_k [s] and tau = t - t_k in [0, T]. Before the first knot the first one is
held; from the last knot on its position is held at rest (zero velocity and acceleration).

JTC's interpolation method "none" (`SplineDegree.NONE`) joins nothing: for t_k <= t < t_{k+1}
the sample is knot k+1 as given (its velocities and accelerations, none derived), the next
waypoint; with `start_held`, the first segment holds knot 0 instead (JTC holds the state the
trajectory started from until its first point is due).

Each segment is stored as the coefficients c_0..c_5 of q(tau) = sum_i c_i tau^i (n joints at once),
so a sample is one dot product per derivative.
"""

from __future__ import annotations

import bisect
import itertools
from enum import IntEnum

import numpy as np

from control_core.references.joint_reference import JointReference
from control_core.time import seconds

COEFFICIENTS = 6  # up to the quintic


class SplineDegree(IntEnum):
    NONE = 0
    LINEAR = 1
    CUBIC = 3
    QUINTIC = 5


def segment_coefficients(
    duration: float,
    start: JointReference,
    end: JointReference,
    degree: SplineDegree,
) -> np.ndarray:
    """c (6, n) of the polynomial from `start` at tau = 0 to `end` at tau = T = duration [s] > 0.

    With D = q_1 - q_0 (v = dq/dt, a = d2q/dt2 at the ends 0 and 1):
    - linear: c_0 = q_0, c_1 = D / T;
    - cubic: c_0 = q_0, c_1 = v_0, c_2 = (3 D - (2 v_0 + v_1) T) / T^2, c_3 = (-2 D + (v_0 + v_1) T) / T^3;
    - quintic: c_0 = q_0, c_1 = v_0, c_2 = a_0 / 2,
      c_3 = (20 D - (8 v_1 + 12 v_0) T - (3 a_0 - a_1) T^2) / (2 T^3),
      c_4 = (-30 D + (14 v_1 + 16 v_0) T + (3 a_0 - 2 a_1) T^2) / (2 T^4),
      c_5 = (12 D - 6 (v_1 + v_0) T + (a_1 - a_0) T^2) / (2 T^5).
    """
    q0, q1 = start.positions, end.positions
    v0, v1 = start.velocities, end.velocities
    a0, a1 = start.accelerations, end.accelerations
    delta, t = q1 - q0, duration
    c = np.zeros((COEFFICIENTS, q0.size))
    c[0] = q0
    if degree is SplineDegree.LINEAR:
        c[1] = delta / t
    elif degree is SplineDegree.CUBIC:
        c[1] = v0
        c[2] = (3.0 * delta - (2.0 * v0 + v1) * t) / t**2
        c[3] = (-2.0 * delta + (v0 + v1) * t) / t**3
    else:
        c[1] = v0
        c[2] = 0.5 * a0
        c[3] = (20.0 * delta - (8.0 * v1 + 12.0 * v0) * t - (3.0 * a0 - a1) * t**2) / (2.0 * t**3)
        c[4] = (-30.0 * delta + (14.0 * v1 + 16.0 * v0) * t + (3.0 * a0 - 2.0 * a1) * t**2) / (2.0 * t**4)
        c[5] = (12.0 * delta - 6.0 * (v1 + v0) * t + (a1 - a0) * t**2) / (2.0 * t**5)
    return c


class JointSpline:
    """q_d(t) through knots (t_k [ns], q_k, dq_k, ddq_k) with one spline degree for every segment.

    Args:
        times_ns: knot times [ns], strictly increasing (one knot: a hold).
        knots: the state at each knot, in one joint order.
        degree: the segments' polynomial degree (see the module).
        start_held: for SplineDegree.NONE, knot 0 is the state held until knot 1 is due.
    """

    def __init__(
        self, times_ns: list[int], knots: list[JointReference], degree: SplineDegree, start_held: bool = False
    ) -> None:
        if not knots or len(times_ns) != len(knots):
            raise ValueError(f"{len(times_ns)} knot times for {len(knots)} knots; at least one of each is needed")
        if any(later <= earlier for earlier, later in itertools.pairwise(times_ns)):
            raise ValueError(f"knot times must increase strictly, got {times_ns}")
        self.times_ns = list(times_ns)
        self.degree = degree
        self._first = knots[0]
        self._knots = list(knots)
        self._start_held = start_held
        zero = np.zeros_like(knots[-1].positions)
        self._rest = JointReference(knots[-1].positions, zero, zero)
        self._coefficients = [
            None if degree is SplineDegree.NONE else segment_coefficients(seconds(t1 - t0), k0, k1, degree)
            for t0, t1, k0, k1 in zip(times_ns, times_ns[1:], knots, knots[1:], strict=False)
        ]

    @classmethod
    def hold(cls, time_ns: int, positions: np.ndarray) -> JointSpline:
        """q_d(t) = positions at rest, for every t."""
        zero = np.zeros_like(positions, dtype=float)
        return cls([time_ns], [JointReference(np.array(positions, dtype=float), zero, zero)], SplineDegree.LINEAR)

    @classmethod
    def stop(cls, time_ns: int, positions: np.ndarray, velocities: np.ndarray, duration_ns: int) -> JointSpline:
        """A stop at constant deceleration from (q_0, v_0) at t_0 to rest at t_0 + T:

            q_d(t) = q_0 + v_0 tau - v_0 tau^2 / (2 T),   dq_d/dt = v_0 (1 - tau / T),   tau = t - t_0

        (the cubic Hermite from (q_0, v_0) to (q_0 + v_0 T / 2, 0), whose cubic term vanishes).
        """
        zero = np.zeros_like(positions, dtype=float)
        start = JointReference(np.array(positions, dtype=float), np.array(velocities, dtype=float), zero)
        end = JointReference(start.positions + start.velocities * seconds(duration_ns) / 2.0, zero, zero)
        return cls([time_ns, time_ns + duration_ns], [start, end], SplineDegree.CUBIC)

    @property
    def start_ns(self) -> int:
        return self.times_ns[0]

    @property
    def end_ns(self) -> int:
        """The last knot's time: from then on its position is held."""
        return self.times_ns[-1]

    @property
    def final(self) -> JointReference:
        """The state held from the end on (the last knot's position, at rest)."""
        return self._rest

    def sample(self, time_ns: int) -> JointReference:
        """(q_d, dq_d/dt, d2q_d/dt2) at t [ns]."""
        if time_ns < self.times_ns[0]:
            return self._first
        k = bisect.bisect_right(self.times_ns, time_ns) - 1
        if k >= len(self._coefficients):
            return self._rest
        if self.degree is SplineDegree.NONE:
            return self._knots[k if k == 0 and self._start_held else k + 1]
        tau = seconds(time_ns - self.times_ns[k])
        c = self._coefficients[k]
        powers = tau ** np.arange(COEFFICIENTS - 1)  # 1, tau, ..., tau^4
        position = powers @ c[:5] + powers[4] * tau * c[5]
        velocity = (np.arange(1, COEFFICIENTS) * powers) @ c[1:]
        acceleration = (np.array([2.0, 6.0, 12.0, 20.0]) * powers[:4]) @ c[2:]
        return JointReference(position, velocity, acceleration)

    def __repr__(self) -> str:
        return (
            f"JointSpline({self.degree.name.lower()}, {len(self.times_ns)} knots, "
            f"t = {seconds(self.start_ns)}..{seconds(self.end_ns)} s)"
        )
