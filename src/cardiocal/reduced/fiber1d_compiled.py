"""The 1D fibre's twitch protocol compiled with Numba, for one element and the known components.

:mod:`cardiocal.reduced.fiber1d` advances a batch of twitches with one vectorised Newton iteration
on the law objects: every step costs a few hundred small NumPy operations whatever the batch size,
about 2 ms a step, so the thousands of simulations of a calibration and of the discrepancy stage's
fold fits spend most of their time in Python. Here the same scheme runs twitch by twitch in
compiled scalar code: the same residual and analytic Jacobian (restated in scalar form from the
law classes), the same BDF2 steps with the same predictors and restarts, the same event location by
regula falsi and the same inelastic re-clamp. It differs only in stopping each twitch's Newton
iteration on its own update rather than on the whole batch's, a difference below the Newton
tolerance's square (1e-10 of each unknown's scale).

Known components (others run on the law objects): :class:`~cardiocal.muscle.laws.ExponentialPassive`
(uniaxial), :class:`~cardiocal.muscle.laws.SeriesElement` or
:class:`~cardiocal.muscle.extensions.NonlinearSeriesElement`,
:class:`~cardiocal.muscle.laws.CrossBridge` with its curve n0,
:class:`~cardiocal.muscle.laws.Relaxation` with its curve m0, and
:class:`~cardiocal.muscle.laws.TwitchActivation`,
:class:`~cardiocal.muscle.extensions.PreloadDependentRelaxation` (its delay is a per-twitch
duration) or :class:`~cardiocal.muscle.extensions.LengthDependentActivation`; one element along the
fibre (the configured default: the twitch is converged at N = 1). The tests check the residual
against the law objects' at random states and whole protocols against the law-object path, so the
law objects stay the reference.
"""

from __future__ import annotations

from typing import cast

import numba
import numpy as np

from cardiocal.muscle.extensions import (
    LengthDependentActivation,
    NonlinearSeriesElement,
    PreloadDependentRelaxation,
)
from cardiocal.muscle.laws import (
    CrossBridge,
    ExponentialPassive,
    MuscleLaw,
    Relaxation,
    SeriesElement,
    TwitchActivation,
)

#: per-twitch scalars of the compiled residual, in this order
PARAMETERS = (
    "Es", "mu", "stiffening", "C0", "C1", "C2", "C3", "eta", "k0", "sigma0", "alpha_r",
    "k_atp", "k_rs", "onset", "duration", "ramp", "sensitivity", "activation_reference_strain",
    "afterload", "y_preload",
)  # fmt: skip
_ACTIVATIONS = (TwitchActivation, PreloadDependentRelaxation, LengthDependentActivation)
_SERIES = (SeriesElement, NonlinearSeriesElement)
ISOTONIC = 2  # phase code of fiber1d


def compiled_arguments(
    law: MuscleLaw,
    elements: int,
    preload_strain: np.ndarray,
    afterload_n: np.ndarray,
    y_preload_m: np.ndarray,
) -> tuple | None:
    """(parameters (B, P), n0 knots, n0 values (B, K), m0 knots, m0 values (B, K)) of every twitch,
    or None when a component is not one of the known classes or the fibre has several elements."""
    if elements != 1 or type(law.activation) not in _ACTIVATIONS or type(law.series) not in _SERIES:
        return None
    if (type(law.passive), type(law.crossbridge), type(law.relaxation)) != (
        ExponentialPassive,
        CrossBridge,
        Relaxation,
    ):
        return None
    count = np.size(afterload_n)
    activation, series, passive = cast(TwitchActivation, law.activation), law.series, law.passive
    duration = np.asarray(activation.duration_s, dtype=float)
    if isinstance(activation, PreloadDependentRelaxation):
        duration = duration + np.asarray(activation.delay_s_per_strain, dtype=float) * (
            activation.reference_strain - np.asarray(preload_strain, dtype=float)
        )
    is_length = isinstance(activation, LengthDependentActivation)
    values = {
        "Es": series.Es_pa, "mu": series.mu_pa_s, "stiffening": getattr(series, "stiffening", 0.0),
        "C0": passive.C0_pa, "C1": passive.C1, "C2": passive.C2_pa, "C3": passive.C3,
        "eta": passive.eta_pa_s,
        "k0": law.crossbridge.k0_pa, "sigma0": law.crossbridge.sigma0_pa,
        "alpha_r": law.relaxation.alpha_r_s,
        "k_atp": activation.k_atp_per_s, "k_rs": activation.k_rs_per_s,
        "onset": activation.onset_s, "duration": duration,
        "ramp": activation.ramp_s, "sensitivity": activation.sensitivity if is_length else 0.0,  # type: ignore[attr-defined]  # when is_length
        "activation_reference_strain": activation.reference_strain if is_length else 0.0,  # type: ignore[attr-defined]  # when is_length
        "afterload": afterload_n, "y_preload": y_preload_m,
    }  # fmt: skip
    parameters = np.stack(
        [np.broadcast_to(np.asarray(values[name], dtype=float), (count,)) for name in PARAMETERS],
        axis=1,
    )
    curves = []
    for curve in (law.crossbridge.n0, law.relaxation.m0):
        knots = np.asarray(curve.strain, dtype=float)
        curves += [
            knots,
            np.ascontiguousarray(np.broadcast_to(curve.value, (count, knots.size)), dtype=float),
        ]
    return (np.ascontiguousarray(parameters), *curves)


@numba.njit(cache=True)
def _curve(x, knots, values):
    """:class:`~cardiocal.muscle.curves.PiecewiseLinear` at x: value and slope (0
    outside the knots)."""
    i = min(max(np.searchsorted(knots, x) - 1, 0), knots.size - 2)
    x0, x1 = knots[i], knots[i + 1]
    slope = (values[i + 1] - values[i]) / (x1 - x0)
    t = min(max((x - x0) / (x1 - x0), 0.0), 1.0)
    inside = x >= knots[0] and x <= knots[knots.size - 1]
    return values[i] + t * (values[i + 1] - values[i]), slope if inside else 0.0


@numba.njit(cache=True)
def _logistic(x):
    return 0.5 * (1.0 + np.tanh(0.5 * x))


@numba.njit(cache=True)
def compiled_residual(
    X, c0, H, t, phase, p, n0_x, n0_v, m0_x, m0_v, length, area, mass, R, J, dforce
):
    """``fiber1d._Stepper.residual`` of one twitch, one element, in scalar form: fills the residual
    R, its Jacobian J and the clamp reaction's gradient dforce; returns the lever force. Equations:
    SeriesElement / NonlinearSeriesElement.stress (eq. 4), ExponentialPassive with UNIAXIAL
    kinematics and viscous stress eta q(C) C_t / 2, TwitchActivation.u (with
    LengthDependentActivation's factor), CrossBridge.rates (eq. 3a-b), Relaxation.rate (eq. 2), the
    lumped tip mass and the clamp."""
    Es, mu, gamma, C0, C1, C2, C3, eta = p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7]
    k0, sigma0, alpha_r, k_atp, k_rs, onset, duration, ramp = (
        p[8],
        p[9],
        p[10],
        p[11],
        p[12],
        p[13],
        p[14],
        p[15],
    )
    sensitivity, reference, afterload, y_preload = p[16], p[17], p[18], p[19]
    y, v, ec, kc, tau, w = X[0], X[1], X[2], X[3], X[4], X[5]
    v_t, ec_t, kc_t, tau_t, w_t = (
        c0 * v + H[1],
        c0 * ec + H[2],
        c0 * kc + H[3],
        c0 * tau + H[4],
        c0 * w + H[5],
    )
    y_t = c0 * y + H[0]
    stretch = 1.0 + y / length
    stretch_t = v / length
    C = stretch * stretch
    C_t = 2.0 * stretch * stretch_t
    e = 0.5 * (C - 1.0)
    # series element (eq. 4), stiffening 0 for the linear one
    a, b = 1.0 + 2.0 * e, 1.0 + 2.0 * ec
    S0 = Es * (e - ec) * a / b**3
    S0_e = Es * (a + 2.0 * (e - ec)) / b**3
    S0_ec = Es * (-a / b**3 - 6.0 * (e - ec) * a / b**4)
    factor = 1.0 + gamma * (e - ec) / b
    S = S0 * factor
    S_e = S0_e * factor + S0 * gamma / b
    S_ec = S0_ec * factor + S0 * gamma * (-(1.0 + 2.0 * e) / b**2)
    g = b / a
    active = S * g
    active_e = S_e * g - 2.0 * active / a
    active_ec = S_ec * g + 2.0 * S / a
    # passive: uniaxial invariants J1 = C + 2 C^-1/2, J4 = C
    r = 1.0 / np.sqrt(C)
    ic = 1.0 / C
    dJ1, d2J1 = 1.0 - ic * r, 1.5 * ic * ic * r
    x1, x4 = C + 2.0 * r - 3.0, C - 1.0
    g1, g4 = C0 * np.exp(C1 * x1 * x1), C2 * np.exp(C3 * x4 * x4)
    W1, W4 = 2.0 * C1 * x1 * g1, 2.0 * C3 * x4 * g4
    W11, W44 = (
        2.0 * C1 * g1 * (1.0 + 2.0 * C1 * x1 * x1),
        2.0 * C3 * g4 * (1.0 + 2.0 * C3 * x4 * x4),
    )
    passive = 2.0 * (W1 * dJ1 + W4)
    passive_C = 2.0 * (W11 * dJ1 * dJ1 + W1 * d2J1 + W44)
    q, dq = 1.0 + 0.5 * C**-3.0, -1.5 * C**-4.0
    viscous, viscous_C, viscous_Ct = 0.5 * eta * q * C_t, 0.5 * eta * dq * C_t, 0.5 * eta * q
    sigma = active + passive + viscous
    P = stretch * sigma
    dsigma = (
        active_e * stretch + (passive_C + viscous_C) * 2.0 * stretch + viscous_Ct * 2.0 * stretch_t
    )
    P_stretch = sigma + stretch * dsigma
    P_stretch_t = stretch * viscous_Ct * 2.0 * stretch
    P_ec = stretch * active_ec
    # activation and cross-bridges (eq. 3a-b)
    on = _logistic((t - onset) / ramp)
    off = _logistic((t - onset - duration) / ramp)
    u = k_atp * (on - off) - k_rs * off
    boost = np.exp(sensitivity * (ec - reference))
    u_plus, u_minus = max(u, 0.0) * boost, max(-u, 0.0)
    du_plus = sensitivity * u_plus
    n0, dn0 = _curve(ec, n0_x, n0_v)
    decay = u_plus + w * u_minus
    kc_ec = -du_plus * kc + k0 * (dn0 * u_plus + n0 * du_plus)
    tau_ec = -du_plus * tau + sigma0 * (dn0 * u_plus + n0 * du_plus)
    m0, dm0 = _curve(ec, m0_x, m0_v)
    # residual
    isometric = phase != ISOTONIC
    if isometric:
        R[0], R[1] = y - y_preload, v
        force = area * P + mass * v_t
    else:
        R[0], R[1] = y_t - v, mass * v_t + area * P - afterload
        force = afterload
    R[2] = tau + mu * ec_t - S
    R[3] = kc_t - (-decay * kc + n0 * k0 * u_plus)
    R[4] = tau_t - (-decay * tau + n0 * sigma0 * u_plus + kc * ec_t)
    R[5] = w_t - (m0 - w) / alpha_r
    # Jacobian
    J[:, :] = 0.0
    slope, slope_t = P_stretch / length, P_stretch_t / length
    if isometric:
        J[0, 0], J[1, 1] = 1.0, 1.0
    else:
        J[0, 0], J[0, 1] = c0, -1.0
        J[1, 0], J[1, 1], J[1, 2] = area * slope, mass * c0 + area * slope_t, area * P_ec
    J[2, 4], J[2, 2], J[2, 0] = 1.0, mu * c0 - S_ec, -S_e * stretch / length
    J[3, 3], J[3, 5], J[3, 2] = c0 + decay, u_minus * kc, -kc_ec
    J[4, 4], J[4, 5], J[4, 3], J[4, 2] = c0 + decay, u_minus * tau, -ec_t, -tau_ec - kc * c0
    J[5, 5], J[5, 2] = c0 + 1.0 / alpha_r, -dm0 / alpha_r
    dforce[:] = 0.0
    if isometric:
        dforce[0], dforce[1], dforce[2] = area * slope, area * slope_t + mass * c0, area * P_ec
    return force


@numba.njit(cache=True)
def _solve(
    guess, c0, H, t, phase, p, n0_x, n0_v, m0_x, m0_v, length, area, mass, scale, tolerance, X
):
    """Newton from ``guess`` into X; returns (converged, force linearised at the last
    iterate, strain)."""
    R, J, dforce = np.empty(6), np.empty((6, 6)), np.empty(6)
    X[:] = guess
    for _ in range(25):
        force = compiled_residual(
            X, c0, H, t, phase, p, n0_x, n0_v, m0_x, m0_v, length, area, mass, R, J, dforce
        )
        dX = np.linalg.solve(J, -R)
        X += dX
        if np.all(np.abs(dX) <= tolerance * scale):
            stretch = 1.0 + X[0] / length
            return True, force + np.sum(dforce * dX), 0.5 * (stretch * stretch - 1.0)
    return False, 0.0, 0.0


@numba.njit(cache=True)
def _step(
    X_n,
    X_nm1,
    h,
    h_nm1,
    bdf2,
    t,
    guess,
    phase,
    p,
    n0_x,
    n0_v,
    m0_x,
    m0_v,
    length,
    area,
    mass,
    scale,
    tolerance,
    X,
):
    """One implicit step of size h: BDF2 on the previous step h_nm1, or backward Euler."""
    omega = h / h_nm1
    if bdf2:
        c0 = (1.0 + 2.0 * omega) / ((1.0 + omega) * h)
        H = (-(1.0 + omega) * X_n + (omega**2 / (1.0 + omega)) * X_nm1) / h
    else:
        c0 = 1.0 / h
        H = -X_n / h
    return _solve(
        guess, c0, H, t, phase, p, n0_x, n0_v, m0_x, m0_v, length, area, mass, scale, tolerance, X
    )


@numba.njit(cache=True)
def _event(phase, X, force, afterload, y_preload):
    if phase == 1:
        return force - afterload
    if phase == ISOTONIC:
        return X[0] - y_preload
    return -1.0


@numba.njit(cache=True)
def compiled_protocol(
    X0,
    preload_n,
    strain_p,
    dt,
    steps,
    p_all,
    n0_x,
    n0_v,
    m0_x,
    m0_v,
    length,
    area,
    mass,
    scale,
    tolerance,
    event_iterations,
    record,
    phases,
):
    """``fiber1d._simulate``'s time loop for every twitch (rows of ``X0``, ``p_all``): fills
    ``record`` (B, 7, T: length, force, strain, ec, kc, tau, w) and ``phases`` (B, T); returns the
    step index at which each twitch's Newton iteration failed, or -1."""
    count = X0.shape[0]
    failed = np.full(count, -1)
    X_new, X_e, X_r = np.empty(6), np.empty(6), np.empty(6)
    for b in range(count):
        p, n0_v_b, m0_v_b = p_all[b], n0_v[b], m0_v[b]
        afterload, y_preload = p[18], p[19]
        X = X0[b].copy()
        X_prev, X_prev2 = X.copy(), X.copy()
        phase, smooth_steps, h_prev, bdf2 = 1, 0, dt, False
        force = preload_n[b]
        record[b, 0, 0], record[b, 1, 0], record[b, 2, 0] = length + X[0], force, strain_p[b]
        record[b, 3, 0], record[b, 4, 0], record[b, 5, 0], record[b, 6, 0] = X[2], X[3], X[4], X[5]
        phases[b, 0] = phase
        g_old = _event(phase, X, force, afterload, y_preload)
        for k in range(1, steps + 1):
            if smooth_steps >= 2:
                guess = 3.0 * X - 3.0 * X_prev + X_prev2
            elif bdf2:
                guess = X + (X - X_prev) * (dt / h_prev)
            else:
                guess = X.copy()
            ok, force_new, strain_new = _step(
                X,
                X_prev,
                dt,
                h_prev,
                bdf2,
                k * dt,
                guess,
                phase,
                p,
                n0_x,
                n0_v_b,
                m0_x,
                m0_v_b,
                length,
                area,
                mass,
                scale,
                tolerance,
                X_new,
            )
            if not ok:
                failed[b] = k
                break
            g_new = _event(phase, X_new, force_new, afterload, y_preload)
            h_next, restart = dt, False
            if g_old < 0.0 and g_new >= 0.0:
                lo, g_lo, hi, g_hi, theta = 0.0, g_old, 1.0, g_new, 1.0
                for _ in range(event_iterations):
                    theta = min(max(lo - g_lo * (hi - lo) / (g_hi - g_lo), 1e-6), 1.0)
                    ok, force_e, _ = _step(
                        X,
                        X_prev,
                        theta * dt,
                        h_prev,
                        False,
                        (k - 1) * dt + theta * dt,
                        X,
                        phase,
                        p,
                        n0_x,
                        n0_v_b,
                        m0_x,
                        m0_v_b,
                        length,
                        area,
                        mass,
                        scale,
                        tolerance,
                        X_e,
                    )
                    if not ok:
                        break
                    g_e = _event(phase, X_e, force_e, afterload, y_preload)
                    if g_e < 0.0:
                        lo, g_lo = theta, g_e
                    else:
                        hi, g_hi = theta, g_e
                if not ok:
                    failed[b] = k
                    break
                phase += 1
                if phase == ISOTONIC + 1:
                    X_e[1] = 0.0  # inelastic re-clamp: the tip stops at the event
                rest = max((1.0 - theta) * dt, 1e-9 * dt)
                ok, force_new, strain_new = _step(
                    X_e,
                    X,
                    rest,
                    theta * dt,
                    False,
                    k * dt,
                    X_e,
                    phase,
                    p,
                    n0_x,
                    n0_v_b,
                    m0_x,
                    m0_v_b,
                    length,
                    area,
                    mass,
                    scale,
                    tolerance,
                    X_r,
                )
                if not ok:
                    failed[b] = k
                    break
                X_new[:] = X_r
                h_next, restart = rest, True
                g_new = _event(phase, X_r, force_new, afterload, y_preload)
                if phase == ISOTONIC:
                    g_new = min(g_new, 0.0)
            X_prev2[:] = X_prev
            X_prev[:] = X
            X[:] = X_new
            smooth_steps = 0 if restart else smooth_steps + 1
            h_prev, bdf2, g_old = h_next, not restart, g_new
            record[b, 0, k], record[b, 1, k], record[b, 2, k] = length + X[0], force_new, strain_new
            record[b, 3, k], record[b, 4, k], record[b, 5, k], record[b, 6, k] = (
                X[2],
                X[3],
                X[4],
                X[5],
            )
            phases[b, k] = phase
    return failed
