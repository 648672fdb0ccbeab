"""The configuration space on a grid: free cells and their connected regions (notes 003,
"Obstacles in configuration space").

Cells are face neighbours (4-connected in 2-D); along a continuous joint the grid wraps, so
the first and last cells of that axis are neighbours too. Two configurations whose cells
carry the same label are joined by a chain of free neighbouring cells: at a fine enough step
this is the ground truth of "a path exists" that sampling planners are checked against.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence

import numpy as np
from scipy import ndimage


def grid_axes(lower: Sequence[float], upper: Sequence[float], step: float, wraps: Sequence[bool]) -> list[np.ndarray]:
    """Cell centres per joint: lower, lower + step, ... up to upper (excluded on a wrapping axis,
    where upper is lower again)."""
    axes = []
    for low, high, wrap in zip(lower, upper, wraps, strict=True):
        count = round((high - low) / step) + (0 if wrap else 1)
        axes.append(low + step * np.arange(count))
    return axes


def connected_regions(free: np.ndarray, wraps: Sequence[bool]) -> np.ndarray:
    """Labels of the free cells' connected regions (0 for a colliding cell, 1, 2, ... for the regions)."""
    labels, count = ndimage.label(free)
    parent = np.arange(count + 1)

    def root(label: int) -> int:
        while parent[label] != label:
            parent[label] = parent[parent[label]]
            label = parent[label]
        return label

    for axis, wrap in enumerate(wraps):
        if not wrap:
            continue
        first, last = np.take(labels, 0, axis=axis).ravel(), np.take(labels, -1, axis=axis).ravel()
        for a, b in zip(first, last, strict=True):
            if a and b:
                parent[root(int(a))] = root(int(b))
    roots = np.array([root(label) for label in range(count + 1)])
    _, compact = np.unique(roots, return_inverse=True)  # root 0 (colliding) stays 0
    return compact[labels]


def cell_index(q: np.ndarray, axes: list[np.ndarray], wraps: Sequence[bool]) -> tuple[int, ...]:
    """The index of the cell nearest q (..., n)."""
    index = []
    for value, axis, wrap in zip(np.asarray(q, float), axes, wraps, strict=True):
        step = axis[1] - axis[0]
        k = round((value - axis[0]) / step)
        index.append(k % axis.size if wrap else min(max(k, 0), axis.size - 1))
    return tuple(index)


class GridCSpace:
    """A C-space sampled on a grid from a vectorized clearance function c(q) [m] of q (..., n):
    free cells have c >= required, regions by `connected_regions`.

    Args:
        clearance: c(q) for q of shape (..., n), e.g. `TwoLinkArm.circle_clearance` bound to an obstacle.
        lower, upper: the grid's bounds per joint. step: the cell size [rad or m].
        wraps: per joint, whether the axis wraps (continuous joints).
        required: the clearance a free cell needs [m].
    """

    def __init__(
        self,
        clearance: Callable[[np.ndarray], np.ndarray],
        lower: Sequence[float],
        upper: Sequence[float],
        step: float,
        wraps: Sequence[bool],
        required: float,
    ) -> None:
        self.clearance, self.lower, self.upper = clearance, np.asarray(lower, float), np.asarray(upper, float)
        self.wraps, self.required = tuple(wraps), float(required)
        self.axes = grid_axes(lower, upper, step, wraps)
        cells = np.stack(np.meshgrid(*self.axes, indexing="ij"), axis=-1)
        self.free = self.clearance(cells) >= self.required
        self.labels = connected_regions(self.free, self.wraps)

    def region(self, q: np.ndarray) -> int:
        """The label of q's cell; 0 when q itself or its cell is not free."""
        if self.clearance(np.asarray(q, float)) < self.required:
            return 0
        return int(self.labels[cell_index(q, self.axes, self.wraps)])

    def random_pairs(
        self, count: int, connected: bool, rng: np.random.Generator
    ) -> list[tuple[np.ndarray, np.ndarray]]:
        """count (start, goal) pairs uniform in the bounds, both free, in one region (connected)
        or in two different ones."""
        pairs = []
        while len(pairs) < count:
            start, goal = rng.uniform(self.lower, self.upper, (2, self.lower.size))
            a, b = self.region(start), self.region(goal)
            if a and b and (a == b) == connected:
                pairs.append((start, goal))
        return pairs

    def smallest_clearance_along(self, path: np.ndarray, step: float) -> float:
        """min c(q) over the path's straight segments sampled at max-norm joint steps <= step."""
        smallest = math.inf
        for a, b in itertools.pairwise(np.asarray(path, float)):
            count = max(1, math.ceil(float(np.max(np.abs(b - a))) / step))
            points = a + np.linspace(0.0, 1.0, count + 1)[:, None] * (b - a)
            smallest = min(smallest, float(np.min(self.clearance(points))))
        return smallest
