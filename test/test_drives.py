"""control_core.simulation.drives: cascaded joint drives (position P, velocity PI, anti-windup, gravity feedforward).

Measured on two_link_planar (1 kg point masses, l = 1 m, real gravity) whose dynamics are
integrated here with pinocchio directly (qdd = ABA(q, qd, tau), semi-implicit Euler), commands
every DT = 0.01 s and the drive sampled at each of the SUBSTEPS = 10 sub-steps (1 kHz), as a real
drive runs faster than its command stream.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from control_core.model import robots
from control_core.model.robot_model import RobotModel
from control_core.simulation import drives as drives_module
from control_core.simulation.drives import CascadedDrives, DriveGains, default_gains, drives_directory

DT = 0.01
SUBSTEPS = 10
H = DT / SUBSTEPS
ROBOT = RobotModel.shipped("two_link_planar")
HOME = ROBOT.initial_positions.copy()
GAINS = default_gains(ROBOT)
LIMIT = ROBOT.effort_limit


@dataclass
class Trace:
    """Everything at every sub-step k (time t[k] = (k + 1) H, the state after it, tau during it)."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    integral: np.ndarray

    def window(self, start: float, stop: float = math.inf) -> np.ndarray:
        return (self.t > start - 1e-12) & (self.t < stop + 1e-12)


def simulate(drives: CascadedDrives, command, duration: float, q0: np.ndarray = HOME) -> Trace:
    """Run `duration` seconds from rest at q0; command(drives, t) is called every DT."""
    model = ROBOT.model
    data = model.createData()
    q, qd = np.array(q0, dtype=float), np.zeros(ROBOT.nq)
    drives.reset(q)
    rows: list[tuple] = []
    for k in range(round(duration / DT)):
        command(drives, k * DT)
        for _ in range(SUBSTEPS):
            tau = drives.torque(q, qd)
            qd = qd + H * pin.aba(model, data, q, qd, tau)
            q = q + H * qd
            rows.append((q, qd, tau, drives.integral.copy()))
    q_all, qd_all, tau_all, integral_all = (np.array(column) for column in zip(*rows, strict=True))
    t = H * np.arange(1, len(rows) + 1)
    return Trace(t, q_all, qd_all, tau_all, integral_all)


def hold_then(start: float, action):
    """A command stream: hold the reset position until `start`, then action(drives, t - start)."""

    def command(drives: CascadedDrives, t: float) -> None:
        if t >= start - 1e-12:
            action(drives, t - start)

    return command


def rise_time(t: np.ndarray, y: np.ndarray, final: float) -> float:
    """10 % to 90 % rise time of y(t) from 0 towards `final`."""
    fraction = y / final
    return t[np.argmax(fraction >= 0.9)] - t[np.argmax(fraction >= 0.1)]


def with_feedforward(on: bool) -> DriveGains:
    return dataclasses.replace(GAINS, gravity_feedforward=on)


# (a) velocity commands


VELOCITY_STEP = np.array([0.2, 0.4])  # [rad/s], below saturation: K_v 0.2 + G = 76 N m < 100 N m


def velocity_step(gains: DriveGains) -> Trace:
    """Hold home for 0.5 s (the integrators settle), then the velocity step for 1 s."""
    command = hold_then(0.5, lambda drives, _: drives.set_velocity_target(VELOCITY_STEP))
    return simulate(CascadedDrives(ROBOT, gains, H), command, 1.5)


def final_velocity_error(trace: Trace) -> np.ndarray:
    """|qd - qd_ref| / |qd_ref| averaged over the last 0.1 s."""
    return np.abs(trace.qd[trace.window(1.4)].mean(axis=0) - VELOCITY_STEP) / np.abs(VELOCITY_STEP)


def test_velocity_step_is_tracked_with_a_lag_and_no_steady_state_error_under_gravity():
    trace = velocity_step(GAINS)
    moving = trace.window(0.5)
    for joint in range(ROBOT.nq):
        rise = rise_time(trace.t[moving] - 0.5, trace.qd[moving, joint], VELOCITY_STEP[joint])
        assert DT < rise < 0.3, f"joint {joint}: 10-90 % rise time {rise:.4f} s, expected in ({DT}, 0.3) s"
    error = final_velocity_error(trace)
    assert np.all(error < 0.01), f"velocity error {error} of the step after 1 s, expected < 1 %"
    overshoot = trace.qd[moving].max(axis=0) / VELOCITY_STEP - 1.0
    assert np.all(overshoot < 0.3), f"velocity overshoot {overshoot} (the PI zero's), expected < 30 %"
    assert np.all(np.abs(trace.tau) < LIMIT), "the step was meant to stay below the torque limit"


def test_integral_carries_gravity_when_there_is_no_feedforward():
    integral_only = velocity_step(with_feedforward(False))
    proportional_only = velocity_step(dataclasses.replace(with_feedforward(False), integral_time=np.full(2, 1e6)))
    error_pi, error_p = final_velocity_error(integral_only), final_velocity_error(proportional_only)
    # The gravity load changes as the arm turns, a ramp the PI loop follows with e_v = (dG/dt) T_i / K_v:
    # joint 2, dG_2/dt = -g sin(q1 + q2) (qd1 + qd2) = -5.1 N m/s at the end, e_v = 0.008 rad/s = 2 %.
    assert np.all(error_pi < 0.03), f"velocity error {error_pi} with the integral, expected < 3 %"
    assert np.all(error_pi < 0.1 * error_p), f"velocity error {error_pi} with the integral, {error_p} without"


def test_velocity_command_is_clamped_to_the_velocity_limit():
    drives = CascadedDrives(ROBOT, GAINS, H)
    drives.set_velocity_target([100.0, -100.0])
    drives.torque(HOME, np.zeros(2))
    np.testing.assert_array_equal(drives.velocity_reference, [10.0, -10.0])


# (b) position commands


@pytest.mark.parametrize("gravity_feedforward", [True, False], ids=["gravity_ff", "integral_only"])
def test_position_step_converges_without_steady_state_error_and_bounded_overshoot(gravity_feedforward):
    step = np.array([0.3, -0.3])  # [rad]
    target = HOME + step
    drives = CascadedDrives(ROBOT, with_feedforward(gravity_feedforward), H)
    # sent every cycle with the finite-difference feedforward: a constant target gives qd_ff = 0
    trace = simulate(drives, hold_then(0.5, lambda d, _: d.set_position_target(target)), 2.5)
    moving = trace.window(0.5)
    progress = (trace.q[moving] - HOME) / step
    overshoot = progress.max(axis=0) - 1.0
    assert np.all(overshoot < 0.05), f"overshoot {overshoot} of the step, expected < 5 %"
    error = np.abs(trace.q[-1] - target)
    assert np.all(error < 1e-4), f"error {error} rad 2 s after the step, expected < 1e-4 rad"
    t90 = trace.t[moving][np.argmax(np.all(progress >= 0.9, axis=1))] - 0.5
    assert 0.05 < t90 < 1.0, f"90 % of the step after {t90:.3f} s, expected a lag of 0.05 .. 1 s"


def test_finite_difference_velocity_feedforward_removes_the_ramp_following_error():
    speed = np.array([0.5, -0.5])  # [rad/s]

    def ramp(feedforward):
        def action(drives, t):
            drives.set_position_target(HOME + speed * t, None if feedforward else np.zeros(2))

        trace = simulate(CascadedDrives(ROBOT, GAINS, H), hold_then(0.2, action), 1.2)
        late = trace.window(0.9)
        reference = HOME + speed * (trace.t[late, None] - 0.2)
        return np.abs(reference - trace.q[late]).max(axis=0)

    lag_without, lag_with = ramp(False), ramp(True)
    # without: the P loop needs q_ref - q = qd / K_p = 0.05 rad; with: about half a command period
    np.testing.assert_allclose(lag_without, np.abs(speed) / GAINS.position_gain, rtol=0.1)
    assert np.all(lag_with < 0.1 * lag_without), f"following error {lag_with} with, {lag_without} without qd_ff"


def test_position_feedforward_is_the_finite_difference_of_successive_targets():
    drives = CascadedDrives(ROBOT, GAINS, H)
    drives.reset(HOME)
    drives.set_position_target(HOME + 0.1)
    np.testing.assert_array_equal(drives.velocity_target, 0.0)  # the first target has no predecessor
    for _ in range(SUBSTEPS):
        drives.torque(HOME, np.zeros(2))
    drives.set_position_target(HOME + [0.11, 0.08])
    np.testing.assert_allclose(drives.velocity_target, [1.0, -2.0], rtol=1e-9)  # delta / (10 samples x H)
    drives.set_position_target(HOME, qd_ff=[0.5, 0.5])
    np.testing.assert_array_equal(drives.velocity_target, [0.5, 0.5])
    drives.set_velocity_target([0.0, 0.0])
    drives.set_position_target(HOME + 1.0)  # after a velocity command: a new first target
    np.testing.assert_array_equal(drives.velocity_target, 0.0)


# (c) saturation and anti-windup


def big_step(anti_windup: bool) -> Trace:
    target = HOME + 1.0  # K_p 1 rad = 10 rad/s, K_v 10 rad/s >> 100 N m
    drives = CascadedDrives(ROBOT, GAINS, H, anti_windup=anti_windup)
    return simulate(drives, hold_then(0.2, lambda d, _: d.set_position_target(target)), 3.0)


def test_large_command_saturates_the_torque_and_never_exceeds_the_limit():
    trace = big_step(anti_windup=True)
    assert np.all(np.abs(trace.tau) <= LIMIT), f"max |tau| {np.abs(trace.tau).max(axis=0)} N m above {LIMIT}"
    saturated = np.isclose(np.abs(trace.tau), LIMIT, rtol=0, atol=1e-12)
    assert saturated[:, 0].sum() * H > 0.1, f"joint 1 saturated {saturated[:, 0].sum() * H} s, expected > 0.1 s"
    np.testing.assert_allclose(trace.q[-1], HOME + 1.0, atol=1e-4)


def test_anti_windup_keeps_the_overshoot_after_saturation_small():
    with_aw, without_aw = big_step(anti_windup=True), big_step(anti_windup=False)
    overshoot_with = (with_aw.q - HOME - 1.0).max(axis=0)
    overshoot_without = (without_aw.q - HOME - 1.0).max(axis=0)
    assert np.all(overshoot_with < 0.01), f"overshoot {overshoot_with} rad with anti-windup, expected < 0.01"
    assert np.all(overshoot_without > 0.5), f"overshoot {overshoot_without} rad without anti-windup, expected > 0.5"
    # The integrator itself: without anti-windup it winds up in the direction of the error, far beyond
    # any torque the drive can give; back-calculation keeps it from growing that way (it goes negative
    # instead, holding K_v e_v + I at the limit while e_v is large).
    wound_with, wound_without = with_aw.integral.max(axis=0), without_aw.integral.max(axis=0)
    assert np.all(wound_with < 0.5 * LIMIT), f"integrator reached {wound_with} N m with anti-windup"
    assert np.all(wound_without > 10 * LIMIT), f"integrator reached only {wound_without} N m without anti-windup"


# (d) gravity feedforward


def test_gravity_feedforward_reduces_the_tracking_error_during_a_move():
    amplitude = np.array([0.8, -0.6])  # [rad], a 2 s cosine blend, qd_ff by finite differences
    duration = 2.0

    def move(drives, t):
        s = min(t / duration, 1.0)
        drives.set_position_target(HOME + amplitude * (1.0 - math.cos(math.pi * s)) / 2.0)

    def tracking_error(feedforward):
        trace = simulate(CascadedDrives(ROBOT, with_feedforward(feedforward), H), hold_then(0.0, move), duration)
        s = np.minimum(trace.t / duration, 1.0)
        reference = HOME + amplitude * (1.0 - np.cos(np.pi * s[:, None])) / 2.0
        return np.abs(reference - trace.q).max(axis=0)

    error_with, error_without = tracking_error(True), tracking_error(False)
    # what remains with it is mostly the inertial torque M qdd, which has no feedforward here
    assert np.all(error_with < 0.6 * error_without), (
        f"max tracking error {error_with} rad with gravity feedforward, {error_without} rad without"
    )


# (e) refusals


def gains_with(**changes) -> dict:
    values = {
        "position_gain": [10.0, 10.0],
        "velocity_gain": [200.0, 50.0],
        "integral_time": [0.08, 0.08],
        "torque_limit": [100.0, 100.0],
    }
    values.update(changes)
    return values


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"velocity_gain": [200.0, -1.0]}, "velocity_gain of joint 'joint_2' must be finite and > 0"),
        ({"integral_time": [math.nan, 0.08]}, "integral_time of joint 'joint_1'"),
        ({"position_gain": [10.0, math.inf]}, "position_gain of joint 'joint_2'"),
        ({"position_gain": [10.0]}, "position_gain must have 2 values"),
        ({"torque_limit": [0.0, 100.0]}, "torque_limit of joint 'joint_1' must be > 0"),
        ({"velocity_gain": ["fast", 50.0]}, "velocity_gain must be a list of numbers"),
        ({"gravity_feedforward": "yes"}, "gravity_feedforward must be true or false"),
    ],
)
def test_bad_gains_are_refused_naming_the_field_and_the_joint(changes, message):
    with pytest.raises(ValueError, match=message):
        DriveGains(joint_names=("joint_1", "joint_2"), **gains_with(**changes))


def test_infinite_torque_limit_is_allowed():
    gains = DriveGains(joint_names=("joint_1", "joint_2"), **gains_with(torque_limit=[math.inf, math.inf]))
    assert np.all(np.isinf(gains.torque_limit))


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: CascadedDrives(ROBOT, GAINS, 0.0), "dt must be finite and > 0"),
        (lambda: CascadedDrives(ROBOT, GAINS, DT), r"dt = 0.01 s is too long .* fastest velocity loop is 359.8"),
        (lambda: CascadedDrives(ROBOT, dataclasses.replace(GAINS, integral_time=np.array([0.005, 0.08])), H),
         "integral_time of joint 'joint_1'"),
        (lambda: CascadedDrives(RobotModel.shipped("kuka_kr5"), GAINS, H), "drive gains are for joints"),
        (lambda: CascadedDrives(ROBOT, GAINS, H).set_position_target([0.0]), "q_ref must have 2 values"),
        (lambda: CascadedDrives(ROBOT, GAINS, H).set_velocity_target([0.0, math.nan]), "qd_ref must be finite"),
        (lambda: CascadedDrives(ROBOT, GAINS, H).set_position_target(HOME, qd_ff=[1, 2, 3]), "qd_ff must have"),
        (lambda: default_gains(ROBOT, bandwidth=-1.0), "bandwidth must be finite and > 0"),
    ],
)  # fmt: skip
def test_bad_drive_setups_and_commands_are_refused(make, message):
    with pytest.raises(ValueError, match=message):
        make()


def test_the_simulated_models_armature_enters_the_gains_and_the_sample_period_check():
    heavy = pin.Model(ROBOT.model)  # a copy, as RigidBodyDynamics makes, with reflected rotor inertia
    heavy.armature = np.array([10.0, 10.0])
    np.testing.assert_allclose(default_gains(ROBOT, model=heavy).velocity_gain, GAINS.velocity_gain + 10.0 * 50.0)
    with pytest.raises(ValueError, match="too long"):
        CascadedDrives(ROBOT, GAINS, DT)
    drives = CascadedDrives(ROBOT, GAINS, DT, model=heavy)  # the armature slows the loops: 100 Hz will do
    assert drives.velocity_loop_rates(HOME)[-1] * DT < 1.0
    with pytest.raises(ValueError, match="model has nq = 6"):
        CascadedDrives(ROBOT, GAINS, H, model=RobotModel.shipped("kuka_kr5").model)


MASSLESS_URDF = """<robot name="massless">
  <link name="base"/>
  <joint name="j" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" velocity="1" effort="10"/></joint>
  <link name="arm"/>
</robot>"""


def test_default_gains_refuse_a_robot_without_inertia(tmp_path):
    massless = RobotModel(MASSLESS_URDF)
    with pytest.raises(ValueError, match=r"robot 'massless' has no inertia about joints \['j'\]"):
        default_gains(massless)
    path = tmp_path / "massless.yaml"
    path.write_text("position_gain: [10.0]\n")
    with pytest.raises(ValueError, match=r"lacks \['velocity_gain', 'integral_time'\], and robot 'massless'"):
        DriveGains.from_yaml(path, massless)
    gains = DriveGains.from_values(massless, position_gain=10, velocity_gain=1, integral_time=0.1)
    assert gains == DriveGains.from_values(massless, position_gain=[10], velocity_gain=[1], integral_time=[0.1])
    assert gains != dataclasses.replace(gains, gravity_feedforward=False)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("velocity_gain: [1.0, 2.0]\nspeed: 3\n", r"unknown keys \['speed'\]"),
        ("velocity_gain: [1.0, 2.0, 3.0]\n", "velocity_gain must have 2 values"),
        ("- 1\n- 2\n", "must be a mapping"),
        ("velocity_gain: [1.0\n", "cannot read drive gains"),
    ],
)
def test_bad_gain_files_are_refused_naming_the_file(tmp_path, text, message):
    path = tmp_path / "two_link_planar.yaml"
    path.write_text(text)
    with pytest.raises(ValueError, match=message) as refusal:
        DriveGains.from_yaml(path, ROBOT)
    assert str(path) in str(refusal.value)


# (f) the shipped parameter files


#: Drives are per-joint motor controllers: robots with a passive joint (the acrobots) have none.
FULLY_ACTUATED = [name for name in robots.available() if RobotModel.shipped(name).actuated.all()]


@pytest.mark.parametrize("name", FULLY_ACTUATED)
def test_shipped_gain_files_load_with_one_value_per_joint(name):
    robot = RobotModel.shipped(name)
    path = drives_directory() / f"{name}.yaml"
    assert path.is_file(), f"no drive gains for shipped robot '{name}' at {path}"
    gains = DriveGains.from_yaml(path, robot)
    assert gains.joint_names == tuple(robot.joint_names)
    for field in ("position_gain", "velocity_gain", "integral_time", "torque_limit"):
        assert getattr(gains, field).shape == (robot.nq,), f"{field} of {name}"
    np.testing.assert_array_equal(gains.torque_limit, robot.effort_limit)
    assert gains.gravity_feedforward is True
    assert DriveGains.for_robot(robot) == gains


def test_two_link_gain_file_holds_the_default_gains():
    shipped = DriveGains.for_robot(ROBOT)
    for field in ("position_gain", "velocity_gain", "integral_time"):
        np.testing.assert_allclose(getattr(shipped, field), getattr(GAINS, field), rtol=1e-3, err_msg=field)


def test_missing_file_values_are_derived_from_the_inertia(tmp_path, monkeypatch):
    path = tmp_path / "two_link_planar.yaml"
    path.write_text("position_gain: [5.0, 5.0]\n")
    partial = DriveGains.from_yaml(path, ROBOT)
    np.testing.assert_array_equal(partial.position_gain, [5.0, 5.0])
    np.testing.assert_array_equal(partial.velocity_gain, GAINS.velocity_gain)
    monkeypatch.setattr(drives_module, "drives_directory", lambda: Path(tmp_path / "none"))
    assert DriveGains.for_robot(ROBOT) == GAINS
