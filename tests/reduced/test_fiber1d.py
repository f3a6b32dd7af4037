"""The 1D fibre and the protocol of Fig 2: Jacobian, events, isometry, convergence, energy
balance."""

from __future__ import annotations

import numpy as np
import pytest

from cardiocal.muscle import UNIAXIAL, TwitchContext
from cardiocal.reduced import (
    ISOMETRIC_CONTRACTION,
    ISOMETRIC_RELAXATION,
    ISOTONIC,
    Fiber,
    Protocol,
    passive_stretch,
    simulate_twitches,
)
from cardiocal.reduced.fiber1d import _Stepper


@pytest.mark.parametrize("elements", [1, 3])
@pytest.mark.parametrize("phase", [ISOMETRIC_CONTRACTION, ISOTONIC])
def test_step_jacobian_matches_finite_differences(law, elements, phase):
    fiber = Fiber(5e-3, 1.3e-3, elements, 1000.0)
    context = TwitchContext(np.array([0.01]), np.array([0.05]), np.array([0.4]))
    stepper = _Stepper(law, fiber, context, np.array([1.7e-3]))
    rng = np.random.default_rng(1)
    n = elements
    X = np.concatenate(
        [
            1.7e-3 * np.arange(1, n + 1) / n + 1e-5 * rng.normal(size=n),
            1e-3 * rng.normal(size=n),
            0.38 + 0.01 * rng.random(n),
            3e4 + 1e3 * rng.random(n),
            1.2e4 + 1e3 * rng.random(n),
            1.2 + 0.1 * rng.random(n),
        ]
    )[None, :]
    c0, H = np.array([1500.0]), -1000.0 * X * (1 + 0.01 * rng.normal(size=X.shape))
    args = (c0, H, np.array([0.14]), np.array([phase]), np.array([0.05]), np.arange(1))
    _, _, J, _ = stepper.residual(X, *args)
    for j in range(X.shape[1]):
        h = 1e-7 * max(abs(X[0, j]), 1e-3)
        Xp, Xm = X.copy(), X.copy()
        Xp[0, j] += h
        Xm[0, j] -= h
        fd = (
            stepper.residual(Xp, *args, jacobian=False)[0]
            - stepper.residual(Xm, *args, jacobian=False)[0]
        ) / (2 * h)
        assert np.allclose(J[0, :, j], fd[0], rtol=1e-5, atol=1e-6 * np.abs(fd).max()), j


def test_passive_equilibrium_balances_the_preload(law, fiber):
    preload = np.array([0.003, 0.01, 0.02])
    stretch = passive_stretch(law, fiber, preload)
    stress, _ = law.passive_stress(UNIAXIAL, (stretch**2)[:, None])
    assert np.allclose(fiber.area_m2 * stretch * stress[:, 0], preload, rtol=1e-12)
    assert np.all(np.diff(stretch) > 0)


def test_isometric_twitch_has_constant_length_and_relaxes_to_the_preload(law, fiber):
    sim = simulate_twitches(law, fiber, Protocol(np.array([0.01]), np.array([np.inf]), 0.6, 1e-3))
    assert np.all(sim.phase == ISOMETRIC_CONTRACTION)
    assert np.ptp(sim.length_m) < 1e-15
    assert np.isclose(sim.length_m[0, 0], sim.preload_length_m[0])
    assert sim.force_n.max() > 10 * 0.01  # an active twitch
    assert abs(sim.force_n[0, -1] - 0.01) < 2e-3 * sim.force_n.max()
    n0 = law.crossbridge.n0(sim.ec)[0]
    assert sim.kc_pa.min() >= 0.0 and sim.tau_c_pa.min() >= -1e-9
    assert np.all(sim.tau_c_pa <= 2.5e4 * n0.max() + 1e-9)


def test_protocol_switches_phase_at_the_afterload_and_at_the_preload_length(law, fiber):
    preload, afterload = 0.01, 0.08
    sim = simulate_twitches(
        law, fiber, Protocol(np.array([preload]), np.array([afterload]), 0.5, 1e-3)
    )
    phase, force, length = sim.phase[0], sim.force_n[0], sim.length_m[0]
    assert list(np.unique(phase)) == [1, 2, 3] and np.all(np.diff(phase) >= 0)
    first_iso, last_iso = np.flatnonzero(phase == ISOTONIC)[[0, -1]]
    # (b) below the afterload, clamped at L_p; (c) at F_a and shorter than L_p; (d) clamped at L_p
    # again
    assert np.all(force[:first_iso] < afterload) and force[first_iso - 1] > 0.9 * afterload
    assert np.allclose(length[:first_iso], sim.preload_length_m[0], rtol=1e-12)
    assert np.all(force[phase == ISOTONIC] == afterload)
    assert np.all(length[first_iso + 1 : last_iso + 1] < sim.preload_length_m[0])
    assert np.allclose(length[phase == ISOMETRIC_RELAXATION], sim.preload_length_m[0], rtol=1e-12)
    assert np.all(force[phase == ISOMETRIC_RELAXATION] < afterload)


def test_the_reclamp_is_an_inelastic_impact(law, fiber):
    """At the re-clamp (c) -> (d) the tip stops at once: its impulse m_N v is the clamp's, a delta
    that no sample records, so the first clamped sample is the clamped muscle's force, which falls
    from the afterload (the parallel dashpot's share vanishes with the velocity) and goes on
    falling. Over a sweep of afterloads the located event crosses grid times (rest of its step from
    ~0 to dt): the first clamped sample lies between the afterload and the next sample in every
    twitch, and the drop at the clamp is a smooth function of the afterload. Integrated through the
    rest of the step, the impulse gave m_N v / h_rest there: dips of more than 1 mN below both
    neighbours."""
    afterloads = np.linspace(0.030, 0.060, 40)
    sim = simulate_twitches(
        law, fiber, Protocol(np.full(afterloads.size, 0.01), afterloads, 0.4, 1e-3)
    )
    first = np.argmax(sim.phase == ISOMETRIC_RELAXATION, axis=1)
    assert np.all(first > 0) and np.all(
        sim.phase[np.arange(afterloads.size), first - 1] == ISOTONIC
    )
    rows = np.arange(afterloads.size)
    at_clamp, after = sim.force_n[rows, first], sim.force_n[rows, first + 1]
    assert np.all(at_clamp <= afterloads) and np.all(at_clamp >= after), np.c_[
        afterloads, at_clamp, after
    ]
    # where the event falls in its step moves the first sample along the falling force: the drop
    # below the afterload is smooth in the afterload to within the fall over one step
    drop = afterloads - at_clamp
    fall_per_step = np.max(at_clamp - after)
    assert np.max(np.abs(np.diff(drop, 2))) < 2.0 * fall_per_step


def test_afterload_above_the_isometric_peak_stays_isometric(law, fiber):
    peak = simulate_twitches(
        law, fiber, Protocol(np.array([0.01]), np.array([np.inf]), 0.5, 1e-3)
    ).force_n.max()
    sim = simulate_twitches(
        law,
        fiber,
        Protocol(np.array([0.01, 0.01]), np.array([1.01 * peak, 0.99 * peak]), 0.5, 1e-3),
    )
    assert np.all(sim.phase[0] == ISOMETRIC_CONTRACTION)
    assert ISOTONIC in sim.phase[1]


def test_time_step_convergence_is_second_order(law, fiber):
    """BDF2: the isometric twitch force error falls ~4x when the step is halved."""
    protocol = lambda dt: Protocol(np.array([0.01]), np.array([np.inf]), 0.4, dt)  # noqa: E731
    reference = simulate_twitches(law, fiber, protocol(1.25e-4))
    errors = []
    for dt in (2e-3, 1e-3, 5e-4):
        sim = simulate_twitches(law, fiber, protocol(dt))
        k = int(round(dt / 1.25e-4))
        errors.append(np.abs(sim.force_n[0] - reference.force_n[0, ::k]).max())
    rates = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert rates[0] > 1.5 and rates[1] > 1.8, rates  # pre-asymptotic at 2 ms, then ~2
    assert errors[1] < 2e-3 * reference.force_n.max()


def test_twitch_converges_in_the_number_of_elements(law):
    """With inertia (rho y_tt) the fibre is not exactly homogeneous; the twitch converges as N
    grows."""
    protocol = Protocol(np.array([0.01]), np.array([0.06]), 0.3, 1e-3)
    runs = {
        n: simulate_twitches(law, Fiber(5e-3, 1.3e-3, n, 1000.0), protocol)
        for n in (1, 2, 4, 8, 16)
    }
    reference = runs[16]
    differences = [np.abs(runs[n].length_m - reference.length_m).max() for n in (1, 2, 4, 8)]
    ratios = np.array(differences[:-1]) / np.array(differences[1:])
    assert np.all(ratios > 3.0), (differences, ratios)  # second order in the element size
    assert differences[0] < 1e-3 * np.ptp(reference.length_m)


def test_energy_balance_of_an_isotonic_twitch(law):
    """Work of the lever = change of elastic energy + viscous dissipation + work of the contractile
    element (section 1): Sigma e_t = d(W_e + W_s)/dt + eta q C_t^2/4 + mu ec_t^2 + tau_c ec_t, per
    unit volume."""
    fiber = Fiber(5e-3, 1.3e-3, 1, 0.0)
    sim = simulate_twitches(law, fiber, Protocol(np.array([0.01]), np.array([0.07]), 0.5, 1e-4))
    t, e, ec, tau = sim.time_s, sim.strain[0], sim.ec[0], sim.tau_c_pa[0]
    volume = fiber.area_m2 * fiber.length_m
    increments = 0.5 * (sim.force_n[0][1:] + sim.force_n[0][:-1]) * np.diff(sim.length_m[0])
    work = float(np.sum(increments))
    C = 2 * e + 1
    stored = (
        law.passive_energy(UNIAXIAL, C[None, :])[0] + law.series.energy(e[None, :], ec[None, :])[0]
    )
    mid = lambda x: 0.5 * (x[1:] + x[:-1])  # noqa: E731
    C_t, ec_t = np.diff(C) / np.diff(t), np.diff(ec) / np.diff(t)
    q, _ = UNIAXIAL.viscous_factor(mid(C))
    dissipated = np.sum((100.0 * q * C_t**2 / 4 + 100.0 * ec_t**2 + mid(tau) * ec_t) * np.diff(t))
    balance = volume * (stored[-1] - stored[0] + dissipated)
    scale = float(np.sum(np.abs(increments)))
    # over the closed loop the lever's work is ~0, so the active work must equal the dissipation
    assert abs(work - balance) < 2e-4 * scale, (work, balance, scale)
    assert (
        volume * abs(np.sum(mid(tau) * ec_t * np.diff(t))) > 0.05 * scale
    )  # a non-trivial balance


def test_a_batch_of_parameter_sets_equals_separate_runs(law, fiber):
    """Per-batch parameter arrays (how the calibration's Jacobian is computed) give each twitch
    what a separate run with scalar parameters gives."""
    from cardiocal.muscle import with_parameters

    sigma0 = np.array([2.0e4, 2.5e4, 3.0e4])
    preload, afterload = np.array([0.01, 0.003, 0.01]), np.array([0.06, np.inf, 0.09])
    batch = simulate_twitches(
        with_parameters(
            law, {"crossbridge.sigma0_pa": sigma0, "crossbridge.n0[1]": np.array([0.5, 0.55, 0.6])}
        ),
        fiber,
        Protocol(preload, afterload, 0.4, 1e-3),
    )
    for k in range(3):
        single_law = with_parameters(
            law,
            {"crossbridge.sigma0_pa": float(sigma0[k]), "crossbridge.n0[1]": [0.5, 0.55, 0.6][k]},
        )
        single = simulate_twitches(
            single_law, fiber, Protocol(preload[k : k + 1], afterload[k : k + 1], 0.4, 1e-3)
        )
        assert np.allclose(batch.force_n[k], single.force_n[0], rtol=1e-7, atol=1e-9)
        assert np.allclose(batch.length_m[k], single.length_m[0], rtol=1e-9, atol=1e-12)
        assert np.array_equal(batch.phase[k], single.phase[0])
