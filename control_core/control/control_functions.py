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
        self.gain = positive("gain", gain)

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
        self.saturation = positive("saturation", saturation)
        self.tolerance = positive("tolerance", tolerance)

    def __call__(self, r: np.ndarray) -> np.ndarray:
        return -self.saturation * np.clip(r / self.tolerance, -1.0, 1.0)

    def __repr__(self) -> str:
        return f"SaturatedLinearControl(saturation={self.saturation}, tolerance={self.tolerance})"


class ArctanControl(ControlFunction):
    """f(w) = -K arctan(A w), per component (notes 000, "Generalization").

    Near zero it is linear with slope -K A (exponential decay at rate K A); far from zero
    it saturates at -K pi/2 (a constant rate), a smooth relative of the saturated-linear f.

    Args:
        gain: K [1/s times r's unit], > 0; scalar or per component.
        sharpness: A [1/r's unit], > 0; scalar or per component.
    """

    def __init__(self, gain: float | np.ndarray, sharpness: float | np.ndarray) -> None:
        self.gain = positive("gain", gain)
        self.sharpness = positive("sharpness", sharpness)

    def __call__(self, r: np.ndarray) -> np.ndarray:
        return -self.gain * np.arctan(self.sharpness * r)

    def __repr__(self) -> str:
        return f"ArctanControl(gain={self.gain}, sharpness={self.sharpness})"


class PowerControl(ControlFunction):
    """f(w) = -A |w|^(n-1) w = -A sign(w) |w|^n, per component (notes 000, "Generalization").

    n = 1 is the linear f. For n < 1 the flow r' = f(r) reaches zero in finite time,
    t = |r(0)|^(1-n) / (A (1-n)); for n > 1 it decays slower than any exponential near zero.

    For n < 1 the derivative f'(w) = -A n |w|^(n-1) is unbounded at w = 0, so f is not
    Lipschitz there: in a loop sampled every dt the explicit step r + dt f(r) overshoots
    near zero and settles into the 2-cycle r -> -r of amplitude (A dt / 2)^(1 / (1 - n))
    instead of reaching 0 (6.25e-6 for A = 0.5, n = 0.5, dt = 0.01 s).

    Args:
        gain: A [r's unit^(1-n) / s], > 0; scalar or per component.
        exponent: n, > 0; scalar or per component.
    """

    def __init__(self, gain: float | np.ndarray, exponent: float | np.ndarray) -> None:
        self.gain = positive("gain", gain)
        self.exponent = positive("exponent", exponent)

    def __call__(self, r: np.ndarray) -> np.ndarray:
        # sign(w) |w|^n rather than |w|^(n-1) w: the latter is 0 * inf = nan at w = 0 for n < 1.
        return -self.gain * np.sign(r) * np.abs(r) ** self.exponent

    def __repr__(self) -> str:
        return f"PowerControl(gain={self.gain}, exponent={self.exponent})"


def positive(name: str, value: float | np.ndarray) -> float | np.ndarray:
    """value as a float (or float array), or ValueError naming it unless finite and > 0 (a bool is refused)."""
    array = np.asarray(value, dtype=float)
    if isinstance(value, bool) or not np.all(np.isfinite(array)) or np.any(array <= 0.0):
        raise ValueError(f"{name} must be finite and > 0, got {value!r}")
    return float(array) if array.ndim == 0 else array
