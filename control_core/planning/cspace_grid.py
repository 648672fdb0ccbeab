"""The configuration space on a grid: free cells and their connected regions (notes 003,
"Obstacles in configuration space").

Cells are face neighbours (4-connected in 2-D); along a continuous joint the grid wraps, so
the first and last cells of that axis are neighbours too. Two configurations whose cells
carry the same label are joined by a chain of free neighbouring cells: at a fine enough step
this is the ground truth of "a path exists" that sampling planners are checked against.
"""

from __future__ import annotations

from collections.abc import Sequence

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
