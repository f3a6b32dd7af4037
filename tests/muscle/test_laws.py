"""The muscle law against exact solutions and energy identities (Caruel 2013 eqs. 2-6)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from cardiocal.muscle import (
    SPHERICAL,
    UNIAXIAL,
    CrossBridge,
    ExponentialPassive,
    MuscleLaw,
    PiecewiseLinear,
    Relaxation,
    SeriesElement,
    TwitchActivation,
)


@pytest.fixture()
def law() -> MuscleLaw:
    return MuscleLaw(
        passive=ExponentialPassive(9.0e4, 4.0e-3, 9.0e4, 4.0e-3, 100.0),
        series=SeriesElement(5.0e6, 100.0),
        crossbridge=CrossBridge(
            6.0e4, 2.5e4, PiecewiseLinear((0.0, 0.2, 0.4), np.array([0.0, 0.55, 1.0]))
        ),
        relaxation=Relaxation(0.12, PiecewiseLinear((0.15, 0.4), np.array([1.8, 1.0]))),
        activation=TwitchActivation(25.0, 18.0, 0.012, 0.13),
    )


def test_curve_values_slopes_and_batches():
    curve = PiecewiseLinear((0.0, 0.2, 0.4), np.array([0.0, 0.5, 1.0]))
    x = np.array([[-0.1, 0.0, 0.1, 0.3, 0.5]])
    value, slope = curve(x)
    assert np.allclose(value, [[0.0, 0.0, 0.25, 0.75, 1.0]])
    assert np.allclose(slope, [[0.0, 2.5, 2.5, 2.5, 0.0]])
    batched = PiecewiseLinear((0.0, 0.2, 0.4), np.array([[0.0, 0.5, 1.0], [0.0, 1.0, 1.0]]))
    value, _ = batched(np.array([[0.1], [0.3]]))
    assert np.allclose(value, [[0.25], [1.0]])


@pytest.mark.parametrize("kinematics", [UNIAXIAL, SPHERICAL])
def test_passive_stress_is_twice_the_energy_derivative(law, kinematics):
    """Sigma = 2 dW/dC of the reduced energy (finite differences), and the analytic slope."""
    C = np.array([[0.8, 1.0, 1.3, 1.8, 2.2]])
    stress, slope = law.passive_stress(kinematics, C)
    h = 1e-6
    energy = lambda c: law.passive_energy(kinematics, c)  # noqa: E731
    assert np.allclose(
        stress, 2.0 * (energy(C + h) - energy(C - h)) / (2 * h), rtol=1e-6, atol=1e-6
    )
    assert np.allclose(
        slope,
        (law.passive_stress(kinematics, C + h)[0] - law.passive_stress(kinematics, C - h)[0])
        / (2 * h),
        rtol=1e-5,
        atol=1e-3,
    )
    assert abs(stress[0, 1]) < 1e-9  # stress-free reference


def test_passive_stress_matches_the_papers_closed_forms(law):
    """1D: 2(1 - C^-3/2)(W1 + C^-1/2 W2) + 2 W4 (after eq. 15); 0D: 4(1 - C^-3)(W1 + C W2) + 2 W4
    (section 2.1)."""
    C = np.array([[1.1, 1.5, 2.0]])
    for kinematics, closed in (
        (UNIAXIAL, lambda W1, W2, W4: 2 * (1 - C**-1.5) * (W1 + C**-0.5 * W2) + 2 * W4),
        (SPHERICAL, lambda W1, W2, W4: 4 * (1 - C**-3.0) * (W1 + C * W2) + 2 * W4),
    ):
        J, _, _ = kinematics.invariants(C)
        (W1, W2, W4), _ = law.passive.derivatives(*J)
        assert np.allclose(law.passive_stress(kinematics, C)[0], closed(W1, W2, W4), rtol=1e-12)


def test_viscous_stress_matches_the_paper_and_dissipates(law):
    C = np.array([[0.9, 1.2, 1.8]])
    C_dot = np.array([[-2.0, 0.5, 3.0]])
    stress, _, _ = law.viscous_stress(UNIAXIAL, C, C_dot)
    assert np.allclose(stress, 100.0 / 2 * C_dot * (1 + 0.5 * C**-3.0))
    assert np.all(stress * C_dot >= 0.0)
    sphere, _, _ = law.viscous_stress(SPHERICAL, C, C_dot)
    assert np.allclose(sphere, 100.0 * C_dot * (1 + 2 * C**-6.0))


def test_series_element_derives_from_its_energy(law):
    """S = -dW_s/dec (eq. 4) and sigma_1D = S (1+2ec)/(1+2e) = dW_s/de (eqs. 6, 15)."""
    e = np.array([[0.3, 0.4, 0.1]])
    ec = np.array([[0.29, 0.395, 0.12]])
    S, S_e, S_ec = law.series.stress(e, ec)
    h = 1e-7
    W = law.series.energy
    assert np.allclose(S, -(W(e, ec + h) - W(e, ec - h)) / (2 * h), rtol=1e-6)
    assert np.allclose(
        S * (1 + 2 * ec) / (1 + 2 * e), (W(e + h, ec) - W(e - h, ec)) / (2 * h), rtol=1e-6
    )
    assert np.allclose(
        S_e,
        (law.series.stress(e + h, ec)[0] - law.series.stress(e - h, ec)[0]) / (2 * h),
        rtol=1e-6,
    )
    assert np.allclose(
        S_ec,
        (law.series.stress(e, ec + h)[0] - law.series.stress(e, ec - h)[0]) / (2 * h),
        rtol=1e-6,
    )


def test_crossbridge_exact_solution_at_constant_activation(law):
    """At fixed ec and constant u > 0: kc = n0 k0 (1 - exp(-u t)), tau_c = n0 sigma0 (1 - exp(-u
    t))."""
    ec, u = np.array([[0.3]]), 20.0
    n0 = float(law.crossbridge.n0(ec)[0][0, 0])

    def rhs(t, y):
        kc, tau, *_ = law.crossbridge.rates(
            np.array([[y[0]]]), np.array([[y[1]]]), ec, 0.0, u, 0.0, 1.0
        )
        return [kc[0, 0], tau[0, 0]]

    t = np.linspace(0, 0.3, 31)
    solution = solve_ivp(rhs, (0, 0.3), [0.0, 0.0], t_eval=t, rtol=1e-10, atol=1e-6)
    assert np.allclose(solution.y[0], n0 * 6.0e4 * (1 - np.exp(-u * t)), rtol=1e-6, atol=1e-3)
    assert np.allclose(solution.y[1], n0 * 2.5e4 * (1 - np.exp(-u * t)), rtol=1e-6, atol=1e-3)


def test_crossbridge_signs_and_bound_under_random_activation(law):
    """kc >= 0 and 0 <= tau_c <= n0 sigma0 for any u(t) when the sarcomere does not lengthen (dec/dt
    <= 0), as (3a-b) imply: both are driven by the non-negative source n0 |u|+ and decay at rate
    |u|+ + w|u|-."""
    rng = np.random.default_rng(3)
    knots_t = np.linspace(0, 1, 41)
    u_knots = rng.normal(0, 40.0, knots_t.size)
    rate_knots = -np.abs(rng.normal(0, 0.3, knots_t.size))

    def rhs(t, y):
        kc, tau, ec = (np.array([[v]]) for v in y)
        u = np.interp(t, knots_t, u_knots)
        ec_dot = np.interp(t, knots_t, rate_knots)
        dk, dt, _ = law.crossbridge.rates(kc, tau, ec, ec_dot, max(u, 0.0), max(-u, 0.0), 1.3)
        return [dk[0, 0], dt[0, 0], ec_dot]

    solution = solve_ivp(rhs, (0, 1), [0.0, 0.0, 0.45], max_step=1e-3, rtol=1e-9, atol=1e-9)
    kc, tau, ec = solution.y
    n0 = law.crossbridge.n0(ec[None, :])[0][0]
    assert kc.min() >= -1e-6 and tau.min() >= -1e-6
    assert np.all(tau <= 2.5e4 * n0.max() + 1e-6)
    assert kc.max() > 1e3  # the random activation did contract


def test_crossbridge_partials_match_finite_differences(law):
    kc, tau, ec, ec_dot = (
        np.array([[2e4]]),
        np.array([[1e4]]),
        np.array([[0.3]]),
        np.array([[-0.5]]),
    )
    args = dict(u_plus=np.array([[12.0]]), u_minus=np.array([[3.0]]), w=np.array([[1.4]]))
    _, _, partials = law.crossbridge.rates(kc, tau, ec, ec_dot, **args)
    base = dict(kc=kc, tau=tau, ec=ec, ec_dot=ec_dot, w=args["w"])
    for (f, x), value in partials.items():
        h = 1e-6 * max(abs(float(base[x][0, 0])), 1.0)
        up, down = dict(base), dict(base)
        up[x], down[x] = base[x] + h, base[x] - h

        def call(v):
            return law.crossbridge.rates(
                v["kc"], v["tau"], v["ec"], v["ec_dot"], args["u_plus"], args["u_minus"], v["w"]
            )

        index = 0 if f == "kc" else 1
        fd = (call(up)[index] - call(down)[index]) / (2 * h)
        assert np.allclose(value, fd, rtol=1e-6, atol=1e-8), (f, x)


def test_relaxation_variable_relaxes_to_m0(law):
    w = np.array([[1.0]])
    rate, d_w, d_ec = law.relaxation.rate(w, np.array([[0.15]]))
    assert np.isclose(rate[0, 0], (1.8 - 1.0) / 0.12)
    assert np.isclose(d_w[0, 0], -1 / 0.12)
    assert np.isclose(d_ec[0, 0], (1.0 - 1.8) / 0.25 / 0.12)


def test_activation_signs(law):
    t = np.array([0.0, 0.05, 0.3])
    u = law.activation.u(t)[:, 0]
    assert (
        abs(u[0]) < 0.01 * 25
        and np.isclose(u[1], 25.0, rtol=1e-3)
        and np.isclose(u[2], -18.0, rtol=1e-3)
    )
