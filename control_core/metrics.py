"""Run metrics, pure numpy: how a recorded or simulated run converged and how smooth it was.

- `settling_time`: the first t from which every |r_i(t)| stays below the tolerance
  (the controller's default convergence_tolerance, `TOLERANCE` = 1e-3 m or rad);
- `jerk_rms`: the RMS of the third divided difference of q(t) [rad/s^3];
- `peak_magnitude`, `peak_difference_speed`: max |x| of samples, and max |dq/dt| from the
  differences of q over the stamps [rad/s];
- `largest_magnitude`: max |x_i| of one small vector, for the control cycle;
- `all_finite`: whether a few numbers (a message's) are all finite, for the nodes' input checks.
"""

from __future__ import annotations

import math

import numpy as np

#: Converged when every |r_i| stays below this (the controller's default convergence_tolerance).
TOLERANCE = 1e-3


def settling_time(times: np.ndarray, values: np.ndarray, tolerance: float = TOLERANCE) -> float | None:
    """The first time from which every |r_i| stays below tolerance, or None."""
    outside = np.flatnonzero(~(np.nanmax(np.abs(values), axis=1) < tolerance))
    if outside.size == 0:
        return float(times[0])
    first_inside = outside[-1] + 1
    return float(times[first_inside]) if first_inside < len(times) else None


def jerk_rms(stamps: np.ndarray, positions: np.ndarray) -> float | None:
    """RMS over joints and samples of the third divided difference of q(t) [rad/s^3].

    For uniform sampling this is (q_{k+3} - 3 q_{k+2} + 3 q_{k+1} - q_k) / dt^3.
    """
    if len(stamps) < 4:
        return None
    t, derivative = np.asarray(stamps, dtype=float), np.asarray(positions, dtype=float)
    for _ in range(3):
        dt = np.diff(t)
        derivative = np.diff(derivative, axis=0) / dt[:, None]
        t = 0.5 * (t[1:] + t[:-1])
    return float(np.sqrt(np.mean(derivative**2)))


def peak_magnitude(values: np.ndarray) -> float:
    """max |x| over every sample and component, NaN (a shorter message's gap) left out."""
    return float(np.nanmax(np.abs(values)))


def largest_magnitude(vector: np.ndarray) -> float:
    """max_i |x_i| of one vector (0 when empty), nan when any x_i is nan, as np.max(np.abs(x)).

    In Python floats: on the few numbers of a control cycle, np.max's reduction costs more
    than the cycle's arithmetic on them. max() may pass over a nan; their sum carries it.
    """
    magnitudes = list(map(abs, vector.tolist()))
    return math.nan if math.isnan(sum(magnitudes)) else max(magnitudes, default=0.0)


def all_finite(numbers: list[float]) -> bool:
    """True when every number is finite, as np.all(np.isfinite(x)).

    In Python floats, like largest_magnitude: a nan or an infinity carries into the sum, so a
    finite sum means every number is; only a sum that overflows is looked at number by number.
    """
    return math.isfinite(sum(numbers)) or all(map(math.isfinite, numbers))


def peak_difference_speed(stamps: np.ndarray, positions: np.ndarray) -> float:
    """max |q_{k+1} - q_k| / (t_{k+1} - t_k) over joints and samples [rad/s]; needs two samples."""
    speeds = np.diff(positions, axis=0) / np.diff(stamps)[:, None]
    return float(np.max(np.abs(speeds)))
