"""The core loop reproduces UAIBot's own runs of the notes' Examples 1 and 2, step for step."""

from __future__ import annotations

import numpy as np
import pytest
import uaibot_reference

from graph_tools.examples import EXAMPLES, run_in_core, settle_time

UAIBOT_RUNS = {
    "example1_linear": lambda: uaibot_reference.example_1(uaibot_reference.linear_F),
    "example1_saturated": lambda: uaibot_reference.example_1(uaibot_reference.saturated_F),
    "example2_linear": lambda: uaibot_reference.example_2(uaibot_reference.linear_F),
    "example2_saturated": lambda: uaibot_reference.example_2(uaibot_reference.saturated_F),
}


@pytest.mark.parametrize("name", sorted(EXAMPLES))
def test_core_loop_equals_uaibot_at_every_step(name):
    expected = UAIBOT_RUNS[name]()
    run = run_in_core(EXAMPLES[name])
    assert run.positions.shape == expected.shape
    deviation = np.max(np.abs(run.positions - expected), axis=1)
    worst_step = int(np.argmax(deviation))
    assert deviation.max() <= 1e-6, f"|q - q_uaibot| = {deviation.max():.3g} at step {worst_step}"


@pytest.mark.parametrize(("name", "settles_at"), [("example1_linear", 3.03), ("example1_saturated", 1.29)])
def test_example_1_settles_when_uaibot_does(name, settles_at):
    """Every |r_i| < 1e-3 from t = 3.03 s with F = -2r and from 1.29 s with the saturated F."""
    assert settle_time(run_in_core(EXAMPLES[name])) == pytest.approx(settles_at, abs=1e-9)


@pytest.mark.parametrize("name", ["example2_linear", "example2_saturated"])
def test_example_2_ripples_and_winds_joint_4_past_its_limit_as_in_the_notes(name):
    """Example 2 never gets every |r_i| below 1e-3 and joint 4 passes +190 deg near t = 7.4 s."""
    run = run_in_core(EXAMPLES[name])
    assert settle_time(run) is None
    beyond = np.flatnonzero(run.positions[:, 3] > np.deg2rad(190))
    assert beyond.size and 6.5 < beyond[0] * 0.01 < 8.5, f"joint 4 passes +190 deg at {beyond[:1] * 0.01} s"
    assert np.max(np.abs(run.task_values[-100:, :3])) < 0.02  # still tracking the circle, within 2 cm
