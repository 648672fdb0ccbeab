"""Rigid-body dynamics against the CMU notes (003), integration, the KR5's inertial data, and the
notes' joint torque laws (P, PD, PD + gravity feedforward, computed torque) on their two-link arm."""

from __future__ import annotations

import numpy as np
import pytest

from control_core.control.joint_control import ComputedTorqueControl, PControl, PDControl
from control_core.model.dynamics import RigidBodyDynamics, reflected_rotor_inertia
from control_core.model.robot_model import RobotModel
from control_core.simulation.simulator import SimulatedRobot

G_ACC = 9.81
M1 = M2 = 1.0
L1 = L2 = 1.0


@pytest.fixture(scope="module")
def arm() -> RobotModel:
    return RobotModel.shipped("two_link_planar")


@pytest.fixture(scope="module")
def kr5() -> RobotModel:
    return RobotModel.shipped("kuka_kr5")


def notes_H_C_G(theta: np.ndarray, thetadot: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The notes' closed forms of H(theta), C(theta, thetadot) (a vector) and G(theta)."""
    c1, c2, c12 = np.cos(theta[0]), np.cos(theta[1]), np.cos(theta[0] + theta[1])
    s2 = np.sin(theta[1])
    h12 = M2 * L2**2 + M2 * c2 * L1 * L2
    H = np.array([[(M1 + M2) * L1**2 + M2 * L2**2 + 2 * M2 * c2 * L1 * L2, h12], [h12, M2 * L2**2]])
    C = np.array(
        [
            -M2 * s2 * L1 * L2 * (2 * thetadot[0] + thetadot[1]) * thetadot[1],
            M2 * s2 * L1 * L2 * thetadot[0] ** 2,
        ]
    )
    G = np.array([(M1 + M2) * G_ACC * L1 * c1 + M2 * G_ACC * L2 * c12, M2 * G_ACC * L2 * c12])
    return H, C, G


def random_states(robot: RobotModel, count: int, seed: int, speed: float = 3.0):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        yield (
            rng.uniform(robot.lower, robot.upper),
            rng.uniform(-speed, speed, robot.nq),
            rng.uniform(-0.5, 0.5, robot.nq) * robot.effort_limit,
        )


def simulate(dynamics: RigidBodyDynamics, torque_of, q0, duration: float, dt: float, qd0=None):
    """Closed loop on the sim's effort interface: tau = torque_of(q, qd, t) sent every control
    period dt and held over it (the sim integrates `dynamics`, clamps tau to the effort limits;
    its position and velocity limits are off, as in the notes). Returns t, q(t), qd(t)."""
    steps = round(duration / dt)
    sim = SimulatedRobot(dynamics.robot, dt, initial_positions=q0, enforce_limits=False, dynamics=dynamics)
    if qd0 is not None:
        sim.velocity = np.array(qd0, dtype=float)
    qs, qds = np.empty((steps + 1, sim.q.size)), np.empty((steps + 1, sim.q.size))
    qs[0], qds[0] = sim.q, sim.velocity
    for k in range(steps):
        sim.set_effort_command(torque_of(sim.q, sim.velocity, k * dt))
        sim.step()
        qs[k + 1], qds[k + 1] = sim.q, sim.velocity
    return np.arange(steps + 1) * dt, qs, qds


# The model against the notes ------------------------------------------------------------------


def test_two_link_H_C_G_equal_the_notes_closed_forms_at_200_random_states(arm):
    dynamics = RigidBodyDynamics(arm)
    worst = {"H": 0.0, "C qd": 0.0, "G": 0.0}
    for theta, thetadot, _ in random_states(arm, 200, seed=3, speed=5.0):
        H, C, G = notes_H_C_G(theta, thetadot)
        gravity = dynamics.gravity(theta)
        worst["H"] = max(worst["H"], np.abs(dynamics.mass_matrix(theta) - H).max())
        worst["C qd"] = max(worst["C qd"], np.abs(dynamics.nonlinear_effects(theta, thetadot) - gravity - C).max())
        worst["G"] = max(worst["G"], np.abs(gravity - G).max())
    assert max(worst.values()) <= 1e-9, f"pinocchio vs the notes' closed forms, worst differences: {worst}"


@pytest.mark.parametrize("name", ["two_link_planar", "kuka_kr5"])
def test_acceleration_solves_H_qdd_plus_C_qd_plus_G_equals_tau_minus_losses(name):
    """qdd = H^-1 (tau - C qd - G - D qd - F_c tanh(qd / v_eps)); the two-link arm has no losses."""
    robot = RobotModel.shipped(name)
    dynamics = RigidBodyDynamics(robot)
    if name == "two_link_planar":
        assert not dynamics.damping.any() and not dynamics.friction.any()
    worst = 0.0
    for q, qd, tau in random_states(robot, 100, seed=11):
        H = dynamics.mass_matrix(q)
        expected = np.linalg.solve(H, tau - dynamics.nonlinear_effects(q, qd) - dynamics.losses(qd))
        worst = max(
            worst, np.abs(dynamics.acceleration(q, qd, tau) - expected).max() / max(1.0, np.abs(expected).max())
        )
    assert worst <= 1e-9, f"aba vs H^-1 (tau - C qd - G - losses): relative difference {worst}"


@pytest.mark.parametrize("name", ["two_link_planar", "kuka_kr5"])
def test_inverse_dynamics_of_the_acceleration_plus_losses_gives_back_tau(name):
    robot = RobotModel.shipped(name)
    dynamics = RigidBodyDynamics(robot)
    for q, qd, tau in random_states(robot, 50, seed=12):
        qdd = dynamics.acceleration(q, qd, tau)
        np.testing.assert_allclose(dynamics.inverse_dynamics(q, qd, qdd) + dynamics.losses(qd), tau, atol=1e-9)
        np.testing.assert_allclose(
            dynamics.inverse_dynamics(q, np.zeros_like(q), np.zeros_like(q)), dynamics.gravity(q)
        )


def test_losses_are_damping_plus_a_coulomb_friction_smoothed_below_v_eps(kr5):
    dynamics = RigidBodyDynamics(kr5)
    v_eps = dynamics.friction_velocity
    np.testing.assert_array_equal(dynamics.losses(np.zeros(6)), np.zeros(6))
    for speed in (-1.0, 10 * v_eps, 1.0):
        qd = np.full(6, speed)
        np.testing.assert_allclose(
            dynamics.losses(qd), dynamics.damping * qd + dynamics.friction * np.sign(qd), rtol=1e-8, atol=1e-7
        )
    slope = dynamics.losses(np.full(6, 1e-6)) / 1e-6
    np.testing.assert_allclose(slope, dynamics.damping + dynamics.friction / v_eps, rtol=1e-6)


# Integration -----------------------------------------------------------------------------------


def test_free_two_link_motion_conserves_energy_with_an_error_that_halves_with_twice_the_substeps(arm):
    """From rest, arm horizontal, tau = 0, no damping: 5 s at dt = 0.01 s. Symplectic Euler's
    energy error is bounded and first order in the sub-step h = dt / substeps."""
    errors = {}
    for substeps in (10, 20, 40):
        dynamics = RigidBodyDynamics(arm, substeps=substeps)
        q, qd = np.zeros(2), np.zeros(2)
        start = dynamics.energy(q, qd)
        worst = 0.0
        for _ in range(500):
            q, qd = dynamics.step(q, qd, np.zeros(2), 0.01)
            worst = max(worst, abs(dynamics.energy(q, qd) - start))
        errors[substeps] = worst
    # measured: 0.29, 0.14, 0.071 J while up to about 30 J pass between U and T
    assert errors[10] < 0.6, f"energy error over 5 s with 10 sub-steps: {errors[10]:.3f} J, expected < 0.6 J"
    assert errors[20] < 0.55 * errors[10] and errors[40] < 0.55 * errors[20], f"energy errors by sub-steps: {errors}"


def test_kr5_free_motion_only_loses_energy_to_damping_and_friction(kr5):
    dynamics = RigidBodyDynamics(kr5)
    rng = np.random.default_rng(5)
    for _ in range(3):
        q, qd = rng.uniform(kr5.lower, kr5.upper), np.zeros(6)
        energies = [dynamics.energy(q, qd)]
        for _ in range(200):
            q, qd = dynamics.step(q, qd, np.zeros(6), 0.01)
            energies.append(dynamics.energy(q, qd))
        energies = np.array(energies)
        assert np.diff(energies).max() <= 1e-6, f"energy rose by {np.diff(energies).max()} J in one step"
        assert energies[-1] < energies[0] - 1.0, f"2 s of free fall lost only {energies[0] - energies[-1]} J"
        assert np.all(np.isfinite(qd)) and np.abs(qd).max() < 20.0


def test_step_holds_tau_over_dt_in_substeps_of_semi_implicit_euler(arm):
    dynamics = RigidBodyDynamics(arm, substeps=4)
    q, qd, tau, dt = np.array([0.2, -0.4]), np.array([0.5, 1.0]), np.array([3.0, -1.0]), 0.02
    expected_q, expected_qd = q.copy(), qd.copy()
    for _ in range(4):
        expected_qd = expected_qd + dt / 4 * dynamics.acceleration(expected_q, expected_qd, tau)
        expected_q = expected_q + dt / 4 * expected_qd
    q_next, qd_next = dynamics.step(q, qd, tau, dt)
    np.testing.assert_allclose(q_next, expected_q, rtol=0, atol=1e-15)
    np.testing.assert_allclose(qd_next, expected_qd, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(q, [0.2, -0.4])  # the inputs are not changed


@pytest.mark.parametrize(
    ("arguments", "word"),
    [({"substeps": 0}, "substeps"), ({"substeps": 2.5}, "substeps"), ({"friction_velocity": 0.0}, "friction_velocity")],
)
def test_dynamics_refuses_bad_settings_by_name(arm, arguments, word):
    with pytest.raises(ValueError, match=word):
        RigidBodyDynamics(arm, **arguments)


# KR5 inertial data -----------------------------------------------------------------------------


def test_kr5_mass_matrix_is_symmetric_positive_definite_with_the_rotor_inertia_on_its_diagonal(kr5):
    dynamics = RigidBodyDynamics(kr5)
    bare = RigidBodyDynamics(kr5, armature=np.zeros(6))
    armature = np.array([4e-5 * 80**2, 4e-5 * 100**2, 4e-5 * 80**2, 1e-5 * 73**2, 1e-5 * 73**2, 1e-5 * 45**2])
    np.testing.assert_allclose(reflected_rotor_inertia(kr5.urdf, kr5.joint_names), armature, rtol=1e-12)
    smallest = np.inf
    for q, _, _ in random_states(kr5, 100, seed=21):
        H = dynamics.mass_matrix(q)
        np.testing.assert_array_equal(H, H.T)
        smallest = min(smallest, np.linalg.eigvalsh(H).min())
        np.testing.assert_allclose(H - bare.mass_matrix(q), np.diag(armature), atol=1e-12)
    assert smallest > 0.01, f"smallest eigenvalue of H over 100 configurations: {smallest} kg m^2"


def test_kr5_moving_links_weigh_the_data_sheet_total_less_the_base(kr5):
    masses = [inertia.mass for inertia in kr5.model.inertias]
    assert sum(masses) == pytest.approx(29.0 - 4.97, abs=1e-9)
    assert all(mass > 0 for mass in masses[1:])


def test_kr5_gravity_torque_stays_well_within_the_effort_limits(kr5):
    dynamics = RigidBodyDynamics(kr5)
    rng = np.random.default_rng(8)
    ratios = np.array(
        [np.abs(dynamics.gravity(rng.uniform(kr5.lower, kr5.upper))) / kr5.effort_limit for _ in range(2000)]
    ).max(axis=0)
    # measured: 0.254 (A2, 50.9 N m of 200), 0.135 (A3), below 0.004 on the wrist, 0 on A1
    assert ratios.max() < 0.5, f"max |G_i(q)| / effort limit_i per joint: {ratios.round(3).tolist()}"


def test_kr5_gravity_torque_holds_the_arm_still(kr5):
    dynamics = RigidBodyDynamics(kr5)
    for q, _, _ in random_states(kr5, 30, seed=31):
        still = np.zeros(6)
        assert np.abs(dynamics.acceleration(q, still, dynamics.gravity(q))).max() < 1e-9
        q_next, qd_next = q, still
        for _ in range(100):
            q_next, qd_next = dynamics.step(q_next, qd_next, dynamics.gravity(q), 0.01)
        assert np.abs(q_next - q).max() < 1e-9 and np.abs(qd_next).max() < 1e-9, (
            f"tau = G(q) for 1 s moved the arm by {np.abs(q_next - q).max()} rad"
        )


# The notes' control experiments on the two-link arm --------------------------------------------

#: The arm hangs at rest and is sent to theta*, with the notes' gains k_P = -50, k_D = -20.
START = np.array([-np.pi / 2, 0.0])
TARGET = np.array([np.pi / 6, np.pi / 6])
KP, KD = 50.0, 20.0
#: The notes simulate in continuous time: here tau is recomputed every 1 ms sub-step.
CONTROL_DT = 0.001


@pytest.fixture(scope="module")
def continuous(arm) -> RigidBodyDynamics:
    return RigidBodyDynamics(arm, substeps=1)


def sign_changes(values: np.ndarray) -> int:
    return int(np.count_nonzero(np.diff(np.sign(values)) != 0))


def test_p_control_alone_oscillates_and_never_settles(continuous):
    control = PControl(KP, TARGET)
    t, q, qd = simulate(continuous, control.torque, START, 10.0, CONTROL_DT)
    error = TARGET - q
    late = t >= 5.0
    changes = [sign_changes(error[late, i]) for i in range(2)]
    swing = np.ptp(error[t >= 8.0], axis=0)
    # measured: 5 and 13 sign changes, swings of 3.5 and 2.3 rad, speeds up to 8 and 11 rad/s
    assert min(changes) >= 3, f"sign changes of theta* - theta in the last 5 s per joint: {changes}"
    assert swing.min() > 0.5, f"the error still swings by {swing} rad in the last 2 s"
    assert np.abs(qd[t >= 9.0]).max(axis=0).min() > 1.0, "a joint is (nearly) at rest in the last second"


def test_p_control_held_over_10_ms_gains_energy_that_the_1_ms_loop_keeps(arm, continuous):
    """Closed-loop energy T + U + Kp |theta* - theta|^2 / 2 is conserved in continuous time; a
    zero-order hold of 10 ms lags the spring and pumps energy in (an undamped loop at the sim's
    100 Hz is unstable)."""

    def energy(dynamics, q, qd):
        return dynamics.energy(q, qd) + 0.5 * KP * np.sum((TARGET - q) ** 2)

    control = PControl(KP, TARGET)
    held = RigidBodyDynamics(arm, substeps=10)
    gained = {}
    for dynamics, dt in ((continuous, CONTROL_DT), (held, 0.01)):
        _, q, qd = simulate(dynamics, control.torque, START, 10.0, dt)
        gained[dt] = energy(dynamics, q[-1], qd[-1]) - energy(dynamics, q[0], qd[0])
    # measured: +2.7 J at 1 ms, +738 J at 10 ms (start: 87 J; tau clamped to the 100 N m limits)
    assert abs(gained[CONTROL_DT]) < 5.0 and gained[0.01] > 100.0, f"energy gained in 10 s by control period: {gained}"


def pd_equilibrium(dynamics: RigidBodyDynamics) -> np.ndarray:
    """theta* - theta at rest under plain PD: Kp e = G(theta* - e), by fixed-point iteration, a
    contraction since ||dG/dtheta|| <= (2 + sqrt 2) g = 33.5 N m/rad < Kp."""
    error = np.zeros(2)
    for _ in range(200):
        error = dynamics.gravity(TARGET - error) / KP
    return error


def test_pd_without_gravity_compensation_stops_short_where_kp_e_equals_G(continuous):
    control = PDControl(KP, KD, TARGET)
    _, q, qd = simulate(continuous, control.torque, START, 10.0, CONTROL_DT)
    error, predicted = TARGET - q[-1], pd_equilibrium(continuous)
    assert np.abs(qd[-1]).max() < 1e-4, f"still moving at 10 s: qd = {qd[-1]}"
    assert np.abs(error).max() > 0.1, f"steady-state error {error} rad should be clearly nonzero"
    # measured: e = (0.5804, 0.1887) rad
    np.testing.assert_allclose(error, predicted, atol=1e-5, err_msg="steady state vs Kp e = G(theta)")


def test_pd_with_gravity_feedforward_reaches_the_target(continuous):
    control = PDControl(KP, KD, TARGET, gravity_feedforward=continuous.gravity(TARGET))
    t, q, qd = simulate(continuous, control.torque, START, 10.0, CONTROL_DT)
    error = np.abs(TARGET - q).max(axis=1)
    # measured: within 1e-3 rad from 4.5 s on, 4e-8 rad at 10 s
    assert error[t >= 6.0].max() < 1e-3, f"|theta* - theta| after 6 s up to {error[t >= 6.0].max()} rad"
    assert error[-1] < 1e-6 and np.abs(qd[-1]).max() < 1e-5, f"at 10 s: error {error[-1]} rad, qd {qd[-1]}"


def sinusoids(t: float):
    """q_ref(t) = c + a sin(w t) per joint, with its first two derivatives."""
    c, a, w = np.array([0.3, 0.4]), np.array([0.5, 0.8]), np.array([1.0, 1.7])
    return c + a * np.sin(w * t), a * w * np.cos(w * t), -a * w * w * np.sin(w * t)


@pytest.mark.parametrize(("control_dt", "substeps"), [(0.001, 1), (0.01, 10)], ids=["1kHz", "100Hz"])
def test_computed_torque_tracks_sinusoids_with_an_rms_error_that_falls_as_the_gains_grow(arm, control_dt, substeps):
    """Start 0.1 rad off the reference; Kp = w_n^2, Kd = 2 w_n (critically damped error)."""
    dynamics = RigidBodyDynamics(arm, substeps=substeps)
    rms, late = {}, {}
    for natural_frequency in (5.0, 10.0, 20.0):
        control = ComputedTorqueControl(dynamics, natural_frequency**2, 2.0 * natural_frequency)

        def torque(q, qd, t, control=control):
            return control.torque(q, qd, *sinusoids(t))

        start, start_velocity, _ = sinusoids(0.0)
        t, q, _ = simulate(dynamics, torque, start + [0.1, -0.1], 5.0, control_dt, qd0=start_velocity)
        reference = np.array([sinusoids(time)[0] for time in t])
        error = np.linalg.norm(reference - q, axis=1)
        rms[natural_frequency] = float(np.sqrt(np.mean(error**2)))
        late[natural_frequency] = float(error[t >= 3.0].max())
    # measured at 1 kHz: RMS 0.0316, 0.0223, 0.0158 rad; after 3 s at most 4.3e-4, 2.3e-4, 1.2e-4 rad
    # (at 100 Hz: RMS 0.0312, 0.0223, 0.0158; after 3 s 2.2e-3, 5.7e-4, 2.1e-4)
    values, tails = list(rms.values()), list(late.values())
    assert values[0] > values[1] > values[2], f"RMS tracking error [rad] by w_n [rad/s]: {rms}"
    assert tails[0] > tails[1] > tails[2] and tails[0] < 5e-3, f"max error after 3 s by w_n: {late}"


@pytest.mark.parametrize("name", ["two_link_planar", "kuka_kr5"])
def test_computed_torque_makes_the_acceleration_the_commanded_one(name):
    """Exact linearization: with the plant's own model qdd = qdd_ref + Kd (qd_ref - qd) + Kp (q_ref - q)."""
    robot = RobotModel.shipped(name)
    dynamics = RigidBodyDynamics(robot)
    kp, kd = np.linspace(20.0, 80.0, robot.nq), 9.0
    control = ComputedTorqueControl(dynamics, kp, kd, compensate_losses=True)
    rng = np.random.default_rng(41)
    for q, qd, _ in random_states(robot, 30, seed=42):
        q_ref, qd_ref, qdd_ref = (
            q + rng.normal(0, 0.1, robot.nq),
            rng.normal(0, 1, robot.nq),
            rng.normal(0, 1, robot.nq),
        )
        tau = control.torque(q, qd, q_ref, qd_ref, qdd_ref)
        commanded = qdd_ref + kd * (qd_ref - qd) + kp * (q_ref - q)
        H = dynamics.mass_matrix(q)
        np.testing.assert_allclose(tau, H @ commanded + dynamics.nonlinear_effects(q, qd) + dynamics.losses(qd))
        np.testing.assert_allclose(dynamics.acceleration(q, qd, tau), commanded, atol=1e-8)


# The torque laws' formulas and their refusals --------------------------------------------------


def test_p_and_pd_laws_are_the_notes_formulas_with_positive_gains():
    q, qd, target = np.array([0.1, -0.2]), np.array([1.0, -2.0]), np.array([0.5, 0.5])
    np.testing.assert_allclose(PControl(50.0, target).torque(q, qd), 50.0 * (target - q))
    np.testing.assert_allclose(
        PDControl([50.0, 40.0], [20.0, 10.0], target, np.array([3.0, 1.0])).torque(q, qd),
        np.array([3.0, 1.0]) + np.array([50.0, 40.0]) * (target - q) - np.array([20.0, 10.0]) * qd,
    )
    assert "kp=50.0" in repr(PControl(50.0, target))


@pytest.mark.parametrize(
    ("make", "word"),
    [
        (lambda: PControl(0.0, [0.0, 0.0]), "kp"),
        (lambda: PControl(-1.0, [0.0, 0.0]), "kp"),
        (lambda: PControl(np.nan, [0.0, 0.0]), "kp"),
        (lambda: PControl([1.0, 2.0, 3.0], [0.0, 0.0]), "kp"),
        (lambda: PControl(1.0, [0.0, np.inf]), "target"),
        (lambda: PDControl(1.0, -0.1, [0.0, 0.0]), "kd"),
        (lambda: PDControl(1.0, np.inf, [0.0, 0.0]), "kd"),
        (lambda: PDControl(1.0, 1.0, [0.0, 0.0], np.zeros(3)), "gravity_feedforward"),
    ],
)
def test_torque_laws_refuse_bad_gains_and_vectors_by_name(make, word):
    with pytest.raises(ValueError, match=word):
        make()


@pytest.mark.parametrize(("kp", "kd", "word"), [(0.0, 1.0, "kp"), (1.0, -1.0, "kd"), ([1.0, 2.0, 3.0], 1.0, "kp")])
def test_computed_torque_refuses_bad_gains_by_name(arm, kp, kd, word):
    with pytest.raises(ValueError, match=word):
        ComputedTorqueControl(RigidBodyDynamics(arm), kp, kd)


def test_pd_zero_kd_is_allowed_as_plain_p(arm):
    control = PDControl(10.0, 0.0, [0.0, 0.0])
    np.testing.assert_allclose(control.torque(np.array([0.1, 0.2]), np.array([5.0, 5.0])), [-1.0, -2.0])
