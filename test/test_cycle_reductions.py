"""The control cycle's float reductions equal numpy's own (largest_magnitude, all_finite, limit_velocity)."""

from __future__ import annotations

import warnings

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from control_core.control.outputs import limit_velocity
from control_core.metrics import all_finite, largest_magnitude

VECTORS = arrays(np.float64, st.integers(1, 12), elements=st.floats(allow_nan=True, allow_infinity=True))


@given(VECTORS)
def test_largest_magnitude_is_numpys_max_of_abs_nan_included(vector):
    expected = float(np.max(np.abs(vector)))
    result = largest_magnitude(vector)
    assert result == expected or (np.isnan(expected) and np.isnan(result)), f"{result} != {expected} for {vector}"


def test_largest_magnitude_of_nothing_is_zero():
    assert largest_magnitude(np.array([])) == 0.0


@given(arrays(np.float64, st.integers(0, 20), elements=st.floats(allow_nan=True, allow_infinity=True)))
def test_all_finite_is_numpys_all_isfinite(vector):
    assert all_finite(vector.tolist()) == bool(np.all(np.isfinite(vector))), f"for {vector}"


def test_finite_numbers_whose_sum_overflows_are_all_finite():
    huge = float(np.finfo(np.float64).max)
    assert all_finite([huge, huge, 1.0])
    assert all_finite([-huge, -huge])
    assert not all_finite([huge, huge, np.nan])


@given(
    arrays(np.float64, 6, elements=st.floats(-1e6, 1e6) | st.just(np.nan)),
    arrays(np.float64, 6, elements=st.floats(0.0, 1e3) | st.just(np.inf)),
)
def test_limit_velocity_scales_as_numpys_ratios_do(u, limits):
    """s = 1 / max(|u_i| / limit_i) when it exceeds 1, zero limits and nan included."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # 0 / 0 and x / 0, as numpy has it
        largest = float(np.max(np.abs(u) / limits))
        scaled, scale = limit_velocity(u, limits)
    expected_scale = 1.0 if largest <= 1.0 else 1.0 / largest
    np.testing.assert_array_equal(scale, expected_scale)
    np.testing.assert_array_equal(scaled, u if largest <= 1.0 else u * expected_scale)
