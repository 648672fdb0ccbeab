"""The notes' scalar control functions (linear, saturated-linear, arctan, power) and their flows r' = f(r)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from control_core.control.configuration import CONTROL_FUNCTIONS, make_control_function
from control_core.control.control_functions import (
    ArctanControl,
    LinearControl,
    PowerControl,
    SaturatedLinearControl,
)

FUNCTIONS = [
    LinearControl(2.0),
    SaturatedLinearControl(0.25, 0.01),
    ArctanControl(1.0, 1.0),
    ArctanControl(0.5, 50.0),
    PowerControl(1.0, 0.5),
    PowerControl(2.0, 1.0),
    PowerControl(0.5, 2.0),
    PowerControl(1.0, 3.0),
]
# |w| >= 1e-30 or exactly 0: below that |w|^3 underflows to 0.0 and the sign is lost to rounding, not to f.
values = st.one_of(
    st.just(0.0),
    st.floats(min_value=1e-30, max_value=1e6),
    st.floats(min_value=-1e6, max_value=-1e-30),
)


@pytest.mark.parametrize("f", FUNCTIONS, ids=repr)
@given(w=values)
def test_every_function_is_a_scalar_control_function(f, w):
    """f(0) = 0, f(w) > 0 for w < 0, f(w) < 0 for w > 0, and f continuous at w."""
    value = f(np.array([w]))[0]
    assert np.sign(value) == -np.sign(w), f"f({w}) = {value}: expected the sign of {-w}"
    step = 1e-10 * (1.0 + abs(w))
    jump = np.max(np.abs(f(np.array([w - step, w + step])) - value))
    assert jump <= 1e-4 * (1.0 + abs(value)), f"f jumps by {jump} within {step} of w = {w}"
    assert f(np.zeros(3)).tolist() == [0.0, 0.0, 0.0]


def test_formulas_at_known_points():
    w = np.array([-2.0, -1.0, 0.0, 0.25, 1.0, 4.0])
    np.testing.assert_allclose(ArctanControl(3.0, 2.0)(w), -3.0 * np.arctan(2.0 * w))
    np.testing.assert_allclose(ArctanControl(2.0, 1.0)(np.array([1.0, -1.0])), [-np.pi / 2, np.pi / 2])
    np.testing.assert_allclose(PowerControl(2.0, 0.5)(w), [2 * np.sqrt(2), 2.0, 0.0, -1.0, -2.0, -4.0])
    np.testing.assert_allclose(PowerControl(1.0, 3.0)(w), [8.0, 1.0, 0.0, -(0.25**3), -1.0, -64.0])
    np.testing.assert_allclose(PowerControl(1.5, 1.0)(w), LinearControl(1.5)(w))
    # arctan saturates at K pi / 2, and is linear with slope -K A near zero
    assert ArctanControl(1.0, 1.0)(np.array([1e12]))[0] == pytest.approx(-np.pi / 2)
    assert ArctanControl(2.0, 3.0)(np.array([1e-9]))[0] == pytest.approx(-6e-9)


def test_parameters_apply_per_component():
    r = np.array([0.5, 0.5, -0.5])
    arctan = ArctanControl(np.array([1.0, 2.0, 3.0]), np.array([1.0, 4.0, 2.0]))
    np.testing.assert_allclose(arctan(r), [-np.arctan(0.5), -2 * np.arctan(2.0), 3 * np.arctan(1.0)])
    power = PowerControl(np.array([1.0, 2.0, 1.0]), np.array([0.5, 1.0, 2.0]))
    np.testing.assert_allclose(power(r), [-np.sqrt(0.5), -1.0, 0.25])
    assert power(np.zeros(3)).tolist() == [0.0, 0.0, 0.0]  # no 0 * inf = nan at zero for n < 1


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf"), np.array([1.0, 0.0])])
def test_bad_parameters_are_refused_by_name(bad):
    with pytest.raises(ValueError, match="gain"):
        ArctanControl(bad, 1.0)
    with pytest.raises(ValueError, match="sharpness"):
        ArctanControl(1.0, bad)
    with pytest.raises(ValueError, match="gain"):
        PowerControl(bad, 0.5)
    with pytest.raises(ValueError, match="exponent"):
        PowerControl(1.0, bad)


def test_make_control_function_builds_every_choice_and_keeps_the_old_call():
    assert CONTROL_FUNCTIONS == ("linear", "saturated", "arctan", "power")
    old_call = make_control_function("saturated", 2.0, 0.25, 0.01)
    assert isinstance(old_call, SaturatedLinearControl) and old_call.tolerance == 0.01
    arctan = make_control_function("arctan", 2.0, 0.25, 0.01, sharpness=5.0)
    assert isinstance(arctan, ArctanControl) and (arctan.gain, arctan.sharpness) == (2.0, 5.0)
    power = make_control_function("power", 3.0, 0.25, 0.01, exponent=0.7)
    assert isinstance(power, PowerControl) and (power.gain, power.exponent) == (3.0, 0.7)
    assert make_control_function("power", 1.0, 0.25, 0.01).exponent == 0.5  # the default: finite time
    assert make_control_function("arctan", 1.0, 0.25, 0.01).sharpness == 1.0
    with pytest.raises(ValueError, match="exponent"):
        make_control_function("power", 1.0, 0.25, 0.01, exponent=-1.0)
    with pytest.raises(ValueError, match="one of linear, saturated, arctan, power"):
        make_control_function("sign", 1.0, 0.25, 0.01)


def time_to_tolerance(f, tolerance=1e-3, dt=1e-3, t_max=20.0):
    """The first t with |r(t)| < tolerance along r' = f(r), r(0) = 1 (classical RK4), or inf."""
    r = np.array([1.0])
    for k in range(round(t_max / dt)):
        if abs(r[0]) < tolerance:
            return k * dt
        k1 = f(r)
        k2 = f(r + 0.5 * dt * k1)
        k3 = f(r + 0.5 * dt * k2)
        r = r + dt / 6 * (k1 + 2 * k2 + 2 * k3 + f(r + dt * k3))
    return float("inf")


def arctan_time(gain, sharpness, tolerance=1e-3):
    """t = integral from tolerance to 1 of dr / (K arctan(A r)), by the trapezoid rule on a log grid."""
    r = np.geomspace(tolerance, 1.0, 200_001)
    integrand = r / (gain * np.arctan(sharpness * r))  # dr = r d(ln r)
    return float(np.sum(0.5 * (integrand[1:] + integrand[:-1]) * np.diff(np.log(r))))


SAME_RATE_ARCTAN_SHARPNESS = 10.0
COMPARISON = {
    # name: (f, the exact time for |r| to fall from 1 to 1e-3); every f but the notes' saturated has f(1) = -1.
    "linear K=1": (LinearControl(1.0), np.log(1e3)),
    "saturated A=0.5 w_tol=0.1 (notes)": (SaturatedLinearControl(0.5, 0.1), 0.9 / 0.5 + 0.1 / 0.5 * np.log(100)),
    "saturated A=1 w_tol=0.1": (SaturatedLinearControl(1.0, 0.1), 0.9 + 0.1 * np.log(100)),
    "arctan K=1/arctan(10) A=10": (
        ArctanControl(1.0 / np.arctan(SAME_RATE_ARCTAN_SHARPNESS), SAME_RATE_ARCTAN_SHARPNESS),
        arctan_time(1.0 / np.arctan(SAME_RATE_ARCTAN_SHARPNESS), SAME_RATE_ARCTAN_SHARPNESS),
    ),
    "power A=1 n=0.5": (PowerControl(1.0, 0.5), (1.0 - 1e-3**0.5) / 0.5),
    "power A=1 n=2": (PowerControl(1.0, 2.0), 1e3 - 1.0),
}


def test_flows_from_one_take_the_exact_times_and_saturated_and_power_beat_linear():
    """The notes' comparison, r' = f(r) from r = 1: the time until |r| < 1e-3 for each function.

    linear: ln(1000) = 6.91 s; saturated: (1 - w_tol)/A + (w_tol/A) ln(w_tol/1e-3); power: (1 - 1e-3^(1-n)) / (A (1-n))
    (and r = 0 exactly at t = 1 / (A (1-n)) for n < 1); arctan: the integral of dr / (K arctan(A r)).
    """
    measured = {name: time_to_tolerance(f) for name, (f, _) in COMPARISON.items()}
    for name, (_, exact) in COMPARISON.items():
        if np.isfinite(measured[name]):
            assert measured[name] == pytest.approx(exact, abs=2e-3), f"{name}: {measured[name]} s, exact {exact} s"
    assert measured["power A=1 n=2"] == float("inf")  # 999 s: slower than any exponential near 0
    linear = measured["linear K=1"]
    for name in ("saturated A=0.5 w_tol=0.1 (notes)", "saturated A=1 w_tol=0.1", "power A=1 n=0.5"):
        assert measured[name] < linear, f"{name}: {measured[name]} s, expected < linear's {linear} s"
    assert measured["arctan K=1/arctan(10) A=10"] < linear


def test_power_with_n_below_one_reaches_zero_in_finite_time():
    """n = 0.5, A = 1: sqrt(r) = 1 - t / 2, so r = 0 at t = 2 s while the linear flow is at exp(-2)."""
    assert time_to_tolerance(PowerControl(1.0, 0.5), tolerance=1e-9, dt=1e-4) == pytest.approx(2.0, abs=1e-3)
    assert time_to_tolerance(LinearControl(1.0), tolerance=1e-9, t_max=30.0) == pytest.approx(9 * np.log(10), abs=2e-3)


def test_power_below_one_chatters_in_a_sampled_loop_with_the_documented_amplitude():
    """f'(0) is unbounded: r + dt f(r) cannot settle at 0 and ends in the 2-cycle of amplitude (A dt / 2)^(1/(1-n))."""
    gain, exponent, dt = 0.5, 0.5, 0.01
    f, r = PowerControl(gain, exponent), np.array([1.0])
    for _ in range(2_000):
        r = r + dt * f(r)
    amplitude = (gain * dt / 2) ** (1 / (1 - exponent))
    assert abs(r[0]) == pytest.approx(amplitude, rel=1e-6)
    assert (r + dt * f(r))[0] == pytest.approx(-r[0], rel=1e-6)
