"""A 6-axis force/torque sensor's imperfections: a first-order low-pass filter, a bias and white noise.

Each sample k (every dt [s]) of the true wrench w_k = [f; m] (6,) [N, N m] gives the reading

    y_k = y_(k-1) + a (w_k - y_(k-1)),   a = 1 - exp(-dt / T)      (T = 0: a = 1, no filter)
    reading_k = y_k + b + sigma * n_k,   n_k ~ N(0, I_6)

the exact zero-order-hold discretization of T y' + y = w (a step of w reaches 1 - exp(-t / T) of
its height at t), a constant bias b (6,) and noise of standard deviation sigma = [s_f s_f s_f
s_m s_m s_m] drawn from a generator seeded once, so a run repeats to the bit. y starts at the
first true wrench (a sensor switched on at rest shows no transient).
"""

from __future__ import annotations

import math

import numpy as np


class WrenchSensor:
    """A wrist sensor's reading of the true wrench (module docstring).

    Args:
        dt: the sample period [s] > 0.
        force_noise_std: s_f [N] >= 0. torque_noise_std: s_m [N m] >= 0.
        bias: b (6,) [N, N m]; default zeros.
        time_constant: T [s] >= 0 of the filter (0: none).
        seed: of the noise generator.
    """

    def __init__(
        self,
        dt: float,
        force_noise_std: float = 0.0,
        torque_noise_std: float = 0.0,
        bias: np.ndarray | None = None,
        time_constant: float = 0.0,
        seed: int = 0,
    ) -> None:
        for name, value in (
            ("force_noise_std", force_noise_std),
            ("torque_noise_std", torque_noise_std),
            ("time_constant", time_constant),
        ):
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name} must be a finite number >= 0, got {value}")
        if not (math.isfinite(dt) and dt > 0.0):
            raise ValueError(f"dt must be finite and > 0, got {dt}")
        bias = np.zeros(6) if bias is None else np.array(bias, dtype=float)
        if bias.shape != (6,) or not np.isfinite(bias).all():
            raise ValueError(f"the bias must be 6 finite numbers [fx fy fz mx my mz], got {bias.tolist()}")
        self.bias = bias
        self.noise_std = np.array([force_noise_std] * 3 + [torque_noise_std] * 3)
        self.time_constant = float(time_constant)
        self.gain = 1.0 if time_constant == 0.0 else -math.expm1(-dt / time_constant)  # a = 1 - exp(-dt / T)
        self._noisy = bool(self.noise_std.any())
        self._random = np.random.default_rng(seed)
        self._filtered: np.ndarray | None = None

    def measure(self, wrench: np.ndarray) -> np.ndarray:
        """The reading (6,) of this sample's true wrench (call once per sample)."""
        if self._filtered is None or self.gain == 1.0:
            self._filtered = np.array(wrench, dtype=float)
        else:
            self._filtered = self._filtered + self.gain * (wrench - self._filtered)
        reading = self._filtered + self.bias
        if self._noisy:
            reading = reading + self.noise_std * self._random.standard_normal(6)
        return reading

    def __repr__(self) -> str:
        return (
            f"WrenchSensor(noise_std={self.noise_std[[0, 3]].tolist()}, bias={self.bias.tolist()}, "
            f"time_constant={self.time_constant})"
        )
