"""Scalar control functions F(r), applied per component (notes 000, "Generalization").

A scalar control function f is continuous with f(0) = 0, f(w) > 0 for w < 0 and
f(w) < 0 for w > 0; the control law asks for dr_i/dt = f_i(r_i), so each component of r
falls to zero along f's flow.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np


class ControlFunction(ABC):
    """F(r), the desired rate of the task function [1/s times r's unit]."""

    @abstractmethod
    def __call__(self, r: np.ndarray) -> np.ndarray:
        """F(r), same shape as r."""


class LinearControl(ControlFunction):
    """F(r) = -K r: each component decays as exp(-K t) when the law is exact.

    Args:
        gain: K [1/s], > 0; a scalar or one value per component.
    """

    def __init__(self, gain: float | np.ndarray) -> None:
        self.gain = _positive("gain", gain)

    def __call__(self, r: np.ndarray) -> np.ndarray:
        return -self.gain * r

    def __repr__(self) -> str:
        return f"LinearControl(gain={self.gain})"


class SaturatedLinearControl(ControlFunction):
    """The notes' continuous constant-rate function, per component:

        f(w) = -A            for w > w_tol
        f(w) = -A w / w_tol  for |w| <= w_tol
        f(w) = +A            for w < -w_tol

    so every component falls at the same rate A until it is within w_tol.

    Args:
        saturation: A [1/s times r's unit], > 0; scalar or per component.
        tolerance: w_tol, > 0; scalar or per component.
    """

    def __init__(self, saturation: float | np.ndarray, tolerance: float | np.ndarray) -> None:
        self.saturation = _positive("saturation", saturation)
        self.tolerance = _positive("tolerance", tolerance)

    def __call__(self, r: np.ndarray) -> np.ndarray:
        return -self.saturation * np.clip(r / self.tolerance, -1.0, 1.0)

    def __repr__(self) -> str:
        return f"SaturatedLinearControl(saturation={self.saturation}, tolerance={self.tolerance})"


def _positive(name: str, value: float | np.ndarray) -> float | np.ndarray:
    array = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(array)) or np.any(array <= 0.0):
        raise ValueError(f"{name} must be finite and > 0, got {value}")
    return float(array) if array.ndim == 0 else array
