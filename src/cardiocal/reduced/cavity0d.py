"""The 0D ventricle of Caruel et al. 2013 (section 2.1, Fig 4): a sphere with the muscle law,
pressure-driven valves and a two-stage Windkessel.

Kinematics: a sphere of radius R0 and wall thickness d0 (stress-free), radial displacement y,
C = (1 + y/R0)^2 the orthoradial dilatation (eq. 10), fibres orthoradial (tau_1 = i_phi1).
Equilibrium (end of section 2.1):

    rho d0 y_tt + (d0/R0)(1 + y/R0) Sigma_sph = (Pv - P_ext(V)) (1 + y/R0)^2,
    Sigma_sph = sigma_1D + 4 (1 - C^-3)(W1 + C W2) + 2 W4 + eta C_t (1 + 2 C^-6),

with sigma_1D of eq. (6) and the internal variables of eqs. (2)-(4) (:mod:`cardiocal.muscle.laws`);
P_ext is the pressure of a pericardial restraint (:class:`PericardialRestraint`, zero in the paper).
Outflow (eq. 8): Q = -dV/dt = 4 pi R0^2 (1 + y/R0)^2 y_t with V = 4/3 pi R0^3 (1 + y/R0)^3, and
Q = Q_out - Q_in with the valve laws Q_out = max(Pv - Par, 0)/R_ao, Q_in = max(Pat - Pv, 0)/R_mi
(a closed valve passes no flow). Circulation, eq. (9a-b):
Cp dPar/dt + (Par - Pd)/Rp = Q_out,  Cd dPd/dt + (Pd - Par)/Rp = (Pvs - Pd)/Rd
(the arterial compartment receives the aortic flow; Q_in comes from the atrium, whose pressure
Pat(t) is a given periodic function; a regurgitant mitral valve, :class:`Valves`, sends flow back).

All unknowns (y, y_t, ec, kc, tau_c, w, Par, Pd, Pv) advance together by BDF2 with Newton's method
on a finite-difference Jacobian; the valve laws are piecewise linear, so the phases of the cycle
need no event handling. Cycles are repeated until the state at the start of a cycle changes by less
than a tolerance.

Two implementations of one step, same scheme, same Newton iteration:

* the law objects (:class:`_Cavity`, any component obeying the interfaces of
  :mod:`cardiocal.muscle.laws`, e.g. the extensions of :mod:`cardiocal.muscle.extensions`): one
  batched residual call per Newton iteration, about 150 us a step;
* a Numba-compiled beat (:func:`_compiled_beat`) for the baseline components of
  :mod:`cardiocal.muscle.laws` (exponential passive law, linear series element, cross-bridge
  moments with curve n0, relaxation with curve m0, twitch activation), about 3 us a step. Its
  residual (:func:`_compiled_residual`) restates the equations of those classes in scalar form; the
  tests check it against :meth:`_Cavity.residual` of the law objects at random states, and a whole
  periodic beat against the law-object path, so the law objects stay the reference.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np
from scipy.optimize import brentq

from cardiocal.errors import ConvergenceError, InputError
from cardiocal.muscle.laws import (
    SPHERICAL,
    CrossBridge,
    ExponentialPassive,
    MuscleLaw,
    Relaxation,
    SeriesElement,
    TwitchActivation,
    TwitchContext,
)
from cardiocal.threads import one_blas_thread

FILLING, ISOVOLUMIC_CONTRACTION, EJECTION, ISOVOLUMIC_RELAXATION = 1, 2, 3, 4
PHASE_NAMES = {
    FILLING: "filling",
    ISOVOLUMIC_CONTRACTION: "isovolumic contraction",
    EJECTION: "ejection",
    ISOVOLUMIC_RELAXATION: "isovolumic relaxation",
}
_FIELDS = ("y", "v", "ec", "kc", "tau", "w", "par", "pd", "pv")


@dataclass(frozen=True)
class PericardialRestraint:
    """A pericardial sac on the wall's outer surface (the candidate of the 0D discrepancy family):
    P_ext(V) = stiffness_pa ((V - free_volume_m3) / free_volume_m3)^2 above the sac's free volume,
    0 below; a quadratic stiffening with a continuous slope at the free volume. Zero stiffness is
    the paper's model."""

    stiffness_pa: float = 0.0
    free_volume_m3: float = 1.0e-4

    def pressure_pa(self, volume_m3):
        excess = (
            np.maximum(np.asarray(volume_m3, float) - self.free_volume_m3, 0.0)
            / self.free_volume_m3
        )
        return self.stiffness_pa * excess**2


@dataclass(frozen=True)
class Sphere:
    """The ventricle: a sphere of radius R0 and wall thickness d0 (stress-free), its wall's density,
    and the pressure of a pericardial restraint on its outer surface."""

    radius_m: float
    thickness_m: float
    density_kg_m3: float = 1000.0
    restraint: PericardialRestraint = PericardialRestraint()

    def volume_m3(self, y):
        return 4.0 / 3.0 * np.pi * (self.radius_m + y) ** 3

    def external_pressure_pa(self, y):
        return self.restraint.pressure_pa(self.volume_m3(y))


@dataclass(frozen=True)
class Valves:
    """Pressure-driven valves: Q_out = max(Pv - Par, 0)/R_ao and
    Q_in = max(Pat - Pv, 0)/R_mi - G_reg max(Pv - Pat, 0): a mitral valve that, closed, leaks back
    into the atrium with the regurgitant conductance G_reg (m3/(Pa s); 0, the paper's model: a
    closed valve passes no flow; the candidate of the 0D discrepancy family)."""

    aortic_resistance_pa_s_m3: float
    mitral_resistance_pa_s_m3: float
    mitral_regurgitant_conductance_m3_per_pa_s: float = 0.0

    def flows(self, pv, par, pat):
        q_in = (
            np.maximum(pat - pv, 0.0) / self.mitral_resistance_pa_s_m3
            - self.mitral_regurgitant_conductance_m3_per_pa_s * np.maximum(pv - pat, 0.0)
        )
        return np.maximum(pv - par, 0.0) / self.aortic_resistance_pa_s_m3, q_in


@dataclass(frozen=True)
class Windkessel:
    """Two-stage Windkessel, Caruel 2013 eq. (9a-b)."""

    Cp_m3_per_pa: float
    Rp_pa_s_m3: float
    Cd_m3_per_pa: float
    Rd_pa_s_m3: float
    Pvs_pa: float


@dataclass(frozen=True)
class PeriodicPressure:
    """Pat(t): piecewise linear through (time_s, pressure_pa), repeated with period time_s[-1]."""

    time_s: tuple[float, ...]
    pressure_pa: tuple[float, ...]

    @property
    def period_s(self) -> float:
        return float(self.time_s[-1])

    def __call__(self, t):
        return np.interp(np.mod(t, self.period_s), self.time_s, self.pressure_pa)


@dataclass(frozen=True)
class PeriodicActivation:
    """The activation of one beat repeated with the heart period (u(t) periodic)."""

    beat: Any
    period_s: float

    def rates(self, time_s, context, ec):
        return self.beat.rates(np.mod(time_s, self.period_s), context, ec)


@dataclass(frozen=True)
class CavityResult:
    """The last (periodic) cycle, sampled at every time step, and how many cycles it took."""

    time_s: np.ndarray
    volume_m3: np.ndarray
    outflow_m3_s: np.ndarray
    aortic_flow_m3_s: np.ndarray
    mitral_flow_m3_s: np.ndarray
    ventricular_pressure_pa: np.ndarray
    arterial_pressure_pa: np.ndarray
    distal_pressure_pa: np.ndarray
    atrial_pressure_pa: np.ndarray
    phase: np.ndarray
    cycles_to_steady_state: int
    cycle_changes: tuple[float, ...]

    def metrics(self) -> dict[str, float]:
        V, P = self.volume_m3, self.ventricular_pressure_pa
        edv, esv = float(V.max()), float(V.min())
        work = -float(np.sum(0.5 * (P[1:] + P[:-1]) * np.diff(V)))
        return {
            "edv_m3": edv,
            "esv_m3": esv,
            "stroke_volume_m3": edv - esv,
            "ejection_fraction": (edv - esv) / edv,
            "peak_pressure_pa": float(P.max()),
            "end_diastolic_pressure_pa": float(P[int(np.argmax(V))]),
            "stroke_work_j": work,
            "period_s": float(self.time_s[-1] - self.time_s[0]),
            "cycles_to_steady_state": int(self.cycles_to_steady_state),
        }


def check_circulation(
    windkessel: Windkessel, valves: Valves, atrial: PeriodicPressure, period_s: float, source=None
) -> None:
    """One-line errors for non-positive compliances or resistances and a non-periodic Pat."""
    for name in ("Cp_m3_per_pa", "Rp_pa_s_m3", "Cd_m3_per_pa", "Rd_pa_s_m3"):
        if not getattr(windkessel, name) > 0:
            raise InputError(
                source,
                f"cavity0d.circulation.{name}",
                f"must be > 0, got {getattr(windkessel, name)}",
            )
    for name in ("aortic_resistance_pa_s_m3", "mitral_resistance_pa_s_m3"):
        if not getattr(valves, name) > 0:
            raise InputError(
                source, f"cavity0d.valves.{name}", f"must be > 0, got {getattr(valves, name)}"
            )
    if not valves.mitral_regurgitant_conductance_m3_per_pa_s >= 0:
        raise InputError(
            source,
            "cavity0d.valves.mitral_regurgitant_conductance_m3_per_pa_s",
            f"must be >= 0, got {valves.mitral_regurgitant_conductance_m3_per_pa_s}",
        )
    t, p = np.asarray(atrial.time_s, float), np.asarray(atrial.pressure_pa, float)
    if t.size < 2 or t.size != p.size or t[0] != 0.0 or np.any(np.diff(t) <= 0):
        raise InputError(
            source,
            "cavity0d.atrial_pressure.time_s",
            "must be increasing from 0 with one pressure per time",
        )
    if not np.isclose(t[-1], period_s):
        raise InputError(
            source,
            "cavity0d.atrial_pressure.time_s",
            "not periodic: it must end at the period "
            f"{period_s:g} s (cavity0d.period_s), ends at {t[-1]:g} s",
        )
    if not np.isclose(p[0], p[-1]):
        raise InputError(
            source,
            "cavity0d.atrial_pressure.pressure_pa",
            f"not periodic: it must end at its first pressure, {p[0]:g} Pa, ends at {p[-1]:g} Pa",
        )


def static_pressure(law: MuscleLaw, sphere: Sphere, y) -> np.ndarray:
    """Pv of the passive sphere at rest: Pv = (d0/R0) Sigma_sph / (1 + y/R0), sigma_1D = 0."""
    stretch = 1.0 + np.asarray(y, float) / sphere.radius_m
    stress, _ = law.passive_stress(SPHERICAL, np.atleast_2d(stretch**2))
    return (sphere.thickness_m / sphere.radius_m) * stress.reshape(stretch.shape) / stretch


class _Cavity:
    """One BDF2 step of the cavity on the law objects (any components with the interfaces of
    :mod:`cardiocal.muscle.laws`)."""

    def __init__(self, law, sphere, valves, windkessel, atrial, context):
        self.law, self.sphere, self.valves, self.wk, self.atrial, self.context = (
            law,
            sphere,
            valves,
            windkessel,
            atrial,
            context,
        )
        self.scale, self.residual_scale = _scales(law, sphere)

    def residual(self, X, Xdot, t):
        law, sph, wk = self.law, self.sphere, self.wk
        R0, d0 = sph.radius_m, sph.thickness_m
        y, v, ec, kc, tau, w, par, pd, pv = (X[:, k : k + 1] for k in range(9))
        y_t, v_t, ec_t, kc_t, tau_t, w_t, par_t, pd_t, _ = (Xdot[:, k : k + 1] for k in range(9))
        stretch = 1.0 + y / R0
        C = stretch**2
        C_t = 2.0 * stretch * v / R0
        e = 0.5 * (C - 1.0)
        S, _, _ = law.series.stress(e, ec)
        sigma = (
            S * (1.0 + 2.0 * ec) / (1.0 + 2.0 * e)
            + law.passive_stress(SPHERICAL, C)[0]
            + law.viscous_stress(SPHERICAL, C, C_t)[0]
        )
        up, um, dup, dum = law.activation.rates(t, self.context, ec)
        kc_rate, tau_rate, _ = law.crossbridge.rates(kc, tau, ec, ec_t, up, um, w, dup, dum)
        w_rate, _, _ = law.relaxation.rate(w, ec)
        q_out, q_in = self.valves.flows(pv, par, self.atrial(t))
        R = np.concatenate(
            [
                y_t - v,
                sph.density_kg_m3 * d0 * v_t
                + (d0 / R0) * stretch * sigma
                - (pv - sph.external_pressure_pa(y)) * C,
                tau + law.series.mu_pa_s * ec_t - S,
                kc_t - kc_rate,
                tau_t - tau_rate,
                w_t - w_rate,
                wk.Cp_m3_per_pa * par_t + (par - pd) / wk.Rp_pa_s_m3 - q_out,
                wk.Cd_m3_per_pa * pd_t
                + (pd - par) / wk.Rp_pa_s_m3
                - (wk.Pvs_pa - pd) / wk.Rd_pa_s_m3,
                4.0 * np.pi * R0**2 * C * v + q_out - q_in,
            ],
            axis=1,
        )
        return R / self.residual_scale, q_out[:, 0], q_in[:, 0]

    def step(self, X_n, X_nm1, h, use_bdf2, t_new, guess):
        """One BDF2 (or backward Euler) step from the predictor ``guess``; returns X and
        the valve flows."""
        if use_bdf2:
            c0, H = 1.5 / h, (-2.0 * X_n + 0.5 * X_nm1) / h
        else:
            c0, H = 1.0 / h, -X_n / h
        X = guess.copy()
        steps = 1e-7 * self.scale
        for _ in range(40):
            batch = np.vstack([X, X + np.diag(steps)])
            R, _, _ = self.residual(batch, c0 * batch + H, t_new)
            J = ((R[1:] - R[0]) / steps[:, None]).T
            dX = np.linalg.solve(J, -R[0])
            X = X + dX
            # the finite-difference Jacobian is exact to ~1e-7, so the next update would be
            # ~1e-7 of this one
            if np.all(np.abs(dX) <= 1e-7 * self.scale):
                q_out, q_in = self.valves.flows(X[8], X[6], self.atrial(t_new))
                return X, float(q_out), float(q_in)
        raise ConvergenceError(f"0D cavity: Newton did not converge at t = {t_new:.6g} s")

    def beat(self, state, history, t0, h, record, flows):
        """BDF2 steps from ``t0`` filling ``record[1:]`` and ``flows[1:]``; ``state`` holds
        (X_n, X_n-1, X_n-2) and is advanced in place; returns the number of steps taken so far."""
        for k in range(1, record.shape[0]):
            X, X_prev, X_prev2 = state.copy()
            guess = _predictor(X, X_prev, X_prev2, history)
            X_new, q_out, q_in = self.step(X, X_prev, h, history >= 1, t0 + k * h, guess)
            state[2], state[1], state[0] = X_prev, X, X_new
            history += 1
            record[k], flows[k] = X_new, (q_out, q_in)
        return history


def _scales(law, sphere):
    """Typical sizes of the unknowns (Newton stop, finite-difference steps) and of the residuals."""
    R0 = sphere.radius_m
    scale = np.array(
        [
            R0,
            R0,
            1.0,
            float(law.crossbridge.k0_pa),
            float(law.crossbridge.sigma0_pa),
            1.0,
            1e4,
            1e4,
            1e4,
        ]
    )
    return scale, np.array([R0, 1e4, 1e4, 1e4, 1e4, 1.0, 1e-4, 1e-4, 1e-4])


def _predictor(X, X_prev, X_prev2, history):
    """Quadratic extrapolation from the third step on (linear on the second, constant
    on the first)."""
    if history >= 2:
        return 3.0 * X - 3.0 * X_prev + X_prev2
    return 2.0 * X - X_prev if history == 1 else X.copy()


# Order of the scalars of the compiled residual (see _CompiledCavity).
_SCALARS = (
    "R0", "d0", "rho", "Es", "mu_s", "C0", "C1", "C2", "C3", "eta", "k0", "sigma0", "alpha_r",
    "k_atp", "k_rs", "onset", "duration", "ramp", "period", "R_ao", "R_mi", "Cp", "Rp", "Cd", "Rd",
    "Pvs", "atrial_period",
    "restraint_k", "restraint_v0", "G_reg",
)  # fmt: skip


@numba.njit(cache=True)
def _curve(x, knots, values):
    """:class:`~cardiocal.muscle.curves.PiecewiseLinear`: linear between knots, constant outside."""
    i = min(max(np.searchsorted(knots, x) - 1, 0), knots.size - 2)
    t = min(max((x - knots[i]) / (knots[i + 1] - knots[i]), 0.0), 1.0)
    return values[i] + t * (values[i + 1] - values[i])


@numba.njit(cache=True)
def _compiled_drive(t, p, pat_x, pat_v):
    """The given functions of time: |u|+ and |u|- of TwitchActivation.u (periodic) and Pat(t)."""
    k_atp, k_rs, onset, duration, ramp, period, atrial_period = (
        p[13],
        p[14],
        p[15],
        p[16],
        p[17],
        p[18],
        p[26],
    )
    local = t % period
    on = 0.5 * (1.0 + np.tanh(0.5 * (local - onset) / ramp))
    off = 0.5 * (1.0 + np.tanh(0.5 * (local - onset - duration) / ramp))
    u = k_atp * (on - off) - k_rs * off
    return max(u, 0.0), max(-u, 0.0), np.interp(t % atrial_period, pat_x, pat_v)


@numba.njit(cache=True)
def _compiled_residual(X, Xdot, up, um, pat, p, n0_x, n0_v, m0_x, m0_v, residual_scale, out):
    """:meth:`_Cavity.residual` for the baseline components at one state, in scalar form
    (into ``out``), given |u|+-, Pat of :func:`_compiled_drive`; returns the valve flows
    (Q_out, Q_in). Equations: SeriesElement.stress (eq. 4), ExponentialPassive with SPHERICAL
    kinematics (4(1 - C^-3) W1 + 2 W4, viscous eta (1 + 2C^-6) C_t), CrossBridge.rates (eq. 3a-b),
    Relaxation.rate (eq. 2), Valves, Windkessel (eq. 9), PericardialRestraint, the mitral valve's
    regurgitant conductance G_reg."""
    R0, d0, rho, Es, mu_s, C0, C1, C2, C3, eta = (
        p[0],
        p[1],
        p[2],
        p[3],
        p[4],
        p[5],
        p[6],
        p[7],
        p[8],
        p[9],
    )
    k0, sigma0, alpha_r = p[10], p[11], p[12]
    R_ao, R_mi, Cp, Rp, Cd, Rd, Pvs = p[19], p[20], p[21], p[22], p[23], p[24], p[25]
    restraint_k, restraint_v0, G_reg = p[27], p[28], p[29]
    y, v, ec, kc, tau, w, par, pd, pv = X[0], X[1], X[2], X[3], X[4], X[5], X[6], X[7], X[8]
    stretch = 1.0 + y / R0
    C = stretch * stretch
    C_t = 2.0 * stretch * v / R0
    e = 0.5 * (C - 1.0)
    a, b = 1.0 + 2.0 * e, 1.0 + 2.0 * ec
    S = Es * (e - ec) * a / b**3
    ic = 1.0 / C
    x1, x4 = 2.0 * C + ic * ic - 3.0, C - 1.0
    W1, W4 = 2.0 * C1 * x1 * C0 * np.exp(C1 * x1 * x1), 2.0 * C3 * x4 * C2 * np.exp(C3 * x4 * x4)
    sigma = (
        S * b / a + 2.0 * (W1 * (2.0 - 2.0 * ic**3) + W4) + 0.5 * eta * (2.0 + 4.0 * ic**6) * C_t
    )
    n0 = _curve(ec, n0_x, n0_v)
    decay = up + w * um
    q_out, q_in = max(pv - par, 0.0) / R_ao, max(pat - pv, 0.0) / R_mi - G_reg * max(pv - pat, 0.0)
    excess = max(4.0 / 3.0 * np.pi * R0**3 * stretch**3 - restraint_v0, 0.0) / restraint_v0
    out[0] = Xdot[0] - v
    out[1] = (
        rho * d0 * Xdot[1] + (d0 / R0) * stretch * sigma - (pv - restraint_k * excess * excess) * C
    )
    out[2] = tau + mu_s * Xdot[2] - S
    out[3] = Xdot[3] - (-decay * kc + n0 * k0 * up)
    out[4] = Xdot[4] - (-decay * tau + n0 * sigma0 * up + kc * Xdot[2])
    out[5] = Xdot[5] - (_curve(ec, m0_x, m0_v) - w) / alpha_r
    out[6] = Cp * Xdot[6] + (par - pd) / Rp - q_out
    out[7] = Cd * Xdot[7] + (pd - par) / Rp - (Pvs - pd) / Rd
    out[8] = 4.0 * np.pi * R0 * R0 * C * v + q_out - q_in
    for k in range(9):
        out[k] /= residual_scale[k]
    return q_out, q_in


#: the compiled beat's simplified Newton stops when every update is below this share of its
#: unknown's scale (tighter than the law objects' 1e-7: its Jacobian may be an earlier step's, so
#: its iterates converge linearly, and the tighter stop keeps the two paths equal to round-off)
COMPILED_NEWTON_TOLERANCE = 1e-9
#: it refreshes the Jacobian when an update shrinks by less than this factor on the last one
COMPILED_REFRESH_CONTRACTION = 0.5


@numba.njit(cache=True)
def _compiled_jacobian(
    Xk, Xdot, H, c0, fd, up, um, pat, p, n0_x, n0_v, m0_x, m0_v, residual_scale, R, R_plus, J
):
    """Forward-difference Jacobian of :func:`_compiled_residual` at ``Xk`` (``R`` its
    residual there)."""
    n = Xk.size
    for j in range(n):
        saved = Xk[j]
        Xk[j] = saved + fd[j]
        Xdot[j] = c0 * Xk[j] + H[j]
        _compiled_residual(Xk, Xdot, up, um, pat, p, n0_x, n0_v, m0_x, m0_v, residual_scale, R_plus)
        Xk[j] = saved
        Xdot[j] = c0 * saved + H[j]
        for i in range(n):
            J[i, j] = (R_plus[i] - R[i]) / fd[j]


@numba.njit(cache=True)
def _finite(values):
    """Whether every entry is finite (without the temporary array of ``np.isfinite``)."""
    for value in values:
        if not np.isfinite(value):
            return False
    return True


@numba.njit(cache=True)
def _compiled_newton(
    Xk,
    H,
    c0,
    scale,
    up,
    um,
    pat,
    p,
    n0_x,
    n0_v,
    m0_x,
    m0_v,
    residual_scale,
    inverse,
    refresh,
    exact,
    work,
):
    """Newton's iteration on one step from ``Xk`` (in place). ``exact``: a Jacobian at every
    iterate and the law objects' stop (1e-7 of each unknown's scale), as :meth:`_Cavity.step`;
    else the simplified iteration of :func:`_compiled_beat` on ``inverse`` (recomputed first if
    ``refresh``). Returns 0 (converged), 1 (not in 40 iterations) or 2 (a non-finite residual or a
    singular Jacobian)."""
    R, R_plus, Xdot, J = work[0], work[1], work[2], work[3:]
    n = Xk.size
    fd = 1e-7 * scale
    tolerance = 1e-7 if exact else COMPILED_NEWTON_TOLERANCE
    previous = np.inf
    for _ in range(40):
        for i in range(n):
            Xdot[i] = c0 * Xk[i] + H[i]
        _compiled_residual(Xk, Xdot, up, um, pat, p, n0_x, n0_v, m0_x, m0_v, residual_scale, R)
        if not _finite(R):
            return 2
        if refresh or exact:
            _compiled_jacobian(
                Xk,
                Xdot,
                H,
                c0,
                fd,
                up,
                um,
                pat,
                p,
                n0_x,
                n0_v,
                m0_x,
                m0_v,
                residual_scale,
                R,
                R_plus,
                J,
            )
            if not _finite(J.ravel()):
                return 2
            try:
                inverse[:, :] = np.linalg.inv(J)
            except Exception:  # a singular Jacobian (numba raises LinAlgError)
                return 2
        size = 0.0
        for i in range(n):
            step = 0.0
            for j in range(n):
                step -= inverse[i, j] * R[j]
            Xk[i] += step
            size = max(size, abs(step) / scale[i])
        if size <= tolerance:
            return 0
        refresh = size > COMPILED_REFRESH_CONTRACTION * previous
        previous = size
    return 1


@numba.njit(cache=True)
def _compiled_beat(
    state,
    history,
    t0,
    h,
    scale,
    residual_scale,
    p,
    n0_x,
    n0_v,
    m0_x,
    m0_v,
    pat_x,
    pat_v,
    record,
    flows,
    inverse,
):
    """:meth:`_Cavity.beat` with :func:`_compiled_residual`: the same predictor, BDF2 start and
    equations, solved by a simplified Newton iteration (:func:`_compiled_newton`): the inverse of
    the last Jacobian (``inverse``, kept between steps and beats) is reused while the updates shrink
    by at least :data:`COMPILED_REFRESH_CONTRACTION`, and recomputed (a forward-difference Jacobian
    at the current iterate) when they do not, when the step's coefficient changes and at a beat's
    first step; it stops at :data:`COMPILED_NEWTON_TOLERANCE`. A step it cannot solve is solved
    again from the predictor by the law objects' iteration, whose failure is the beat's, so both
    paths fail at the same step. Returns (steps taken so far, index of a failed step or -1)."""
    n = state.shape[1]
    work = np.empty((3 + n, n))
    Xk, H, start = np.empty(n), np.empty(n), np.empty(n)
    c0_of_inverse = 0.0
    for k in range(1, record.shape[0]):
        X, X_prev, X_prev2 = state[0], state[1], state[2]
        c0 = 1.5 / h if history >= 1 else 1.0 / h
        for i in range(n):
            if history >= 2:
                start[i] = 3.0 * X[i] - 3.0 * X_prev[i] + X_prev2[i]
            elif history == 1:
                start[i] = 2.0 * X[i] - X_prev[i]
            else:
                start[i] = X[i]
            H[i] = (-2.0 * X[i] + 0.5 * X_prev[i]) / h if history >= 1 else -X[i] / h
        t_new = t0 + k * h
        up, um, pat = _compiled_drive(t_new, p, pat_x, pat_v)
        Xk[:] = start
        status = _compiled_newton(
            Xk,
            H,
            c0,
            scale,
            up,
            um,
            pat,
            p,
            n0_x,
            n0_v,
            m0_x,
            m0_v,
            residual_scale,
            inverse,
            k == 1 or c0 != c0_of_inverse,
            False,
            work,
        )
        c0_of_inverse = c0
        if status != 0:
            Xk[:] = start
            if (
                _compiled_newton(
                    Xk,
                    H,
                    c0,
                    scale,
                    up,
                    um,
                    pat,
                    p,
                    n0_x,
                    n0_v,
                    m0_x,
                    m0_v,
                    residual_scale,
                    inverse,
                    True,
                    True,
                    work,
                )
                != 0
            ):
                return history, k
        R, Xdot = work[0], work[2]
        for i in range(n):
            Xdot[i] = c0 * Xk[i] + H[i]
        q_out, q_in = _compiled_residual(
            Xk, Xdot, up, um, pat, p, n0_x, n0_v, m0_x, m0_v, residual_scale, R
        )
        state[2, :] = state[1]
        state[1, :] = state[0]
        state[0, :] = Xk
        history += 1
        record[k] = Xk
        flows[k, 0], flows[k, 1] = q_out, q_in
    return history, -1


class _CompiledCavity:
    """:class:`_Cavity` for a law made of the baseline components, stepped by
    :func:`_compiled_beat`."""

    def __init__(self, arguments, scale, residual_scale):
        self.arguments, self.scale, self.residual_scale = arguments, scale, residual_scale
        # the simplified Newton's Jacobian inverse, kept from beat to beat (NaN: none yet)
        self.inverse = np.full((scale.size, scale.size), np.nan)

    @classmethod
    def of(cls, law, sphere, valves, windkessel, atrial, period_s):
        """The compiled cavity, or None when a component is not one of the baseline classes that
        :func:`_compiled_residual` restates, or a parameter is batched (those run on the
        law objects)."""
        components = (law.passive, law.series, law.crossbridge, law.relaxation, law.activation.beat)
        if tuple(map(type, components)) != (
            ExponentialPassive,
            SeriesElement,
            CrossBridge,
            Relaxation,
            TwitchActivation,
        ):
            return None
        passive, series, crossbridge, relaxation, beat = components
        values = {
            "R0": sphere.radius_m, "d0": sphere.thickness_m, "rho": sphere.density_kg_m3,
            "Es": series.Es_pa, "mu_s": series.mu_pa_s,
            "C0": passive.C0_pa, "C1": passive.C1, "C2": passive.C2_pa, "C3": passive.C3,
            "eta": passive.eta_pa_s,
            "k0": crossbridge.k0_pa, "sigma0": crossbridge.sigma0_pa,
            "alpha_r": relaxation.alpha_r_s,
            "k_atp": beat.k_atp_per_s, "k_rs": beat.k_rs_per_s, "onset": beat.onset_s,
            "duration": beat.duration_s, "ramp": beat.ramp_s,
            "period": period_s, "R_ao": valves.aortic_resistance_pa_s_m3,
            "R_mi": valves.mitral_resistance_pa_s_m3,
            "Cp": windkessel.Cp_m3_per_pa, "Rp": windkessel.Rp_pa_s_m3,
            "Cd": windkessel.Cd_m3_per_pa, "Rd": windkessel.Rd_pa_s_m3,
            "Pvs": windkessel.Pvs_pa, "atrial_period": atrial.period_s,
            "restraint_k": sphere.restraint.stiffness_pa,
            "restraint_v0": sphere.restraint.free_volume_m3,
            "G_reg": valves.mitral_regurgitant_conductance_m3_per_pa_s,
        }  # fmt: skip
        curves = [
            np.asarray(c, dtype=float)
            for c in (
                crossbridge.n0.strain,
                crossbridge.n0.value,
                relaxation.m0.strain,
                relaxation.m0.value,
            )
        ]
        if any(np.size(values[name]) != 1 for name in _SCALARS) or any(c.ndim != 1 for c in curves):
            return None
        p = np.array(
            [float(np.asarray(values[name], dtype=float).reshape(())) for name in _SCALARS]
        )
        arguments = (
            p,
            *curves,
            np.asarray(atrial.time_s, dtype=float),
            np.asarray(atrial.pressure_pa, dtype=float),
        )
        return cls(arguments, *_scales(law, sphere))

    def residual(self, X, Xdot, t):
        """The residual of every row of ``X`` (as :meth:`_Cavity.residual`, for the tests)."""
        R, q_out, q_in = np.empty_like(X), np.empty(X.shape[0]), np.empty(X.shape[0])
        p, *curves, pat_x, pat_v = self.arguments
        for row in range(X.shape[0]):
            up, um, pat = _compiled_drive(float(t), p, pat_x, pat_v)
            q_out[row], q_in[row] = _compiled_residual(
                X[row], Xdot[row], up, um, pat, p, *curves, self.residual_scale, R[row]
            )
        return R, q_out, q_in

    def beat(self, state, history, t0, h, record, flows):
        history, failed = _compiled_beat(
            state,
            history,
            t0,
            h,
            self.scale,
            self.residual_scale,
            *self.arguments,
            record,
            flows,
            self.inverse,
        )
        if failed >= 0:
            raise ConvergenceError(
                f"0D cavity: Newton did not converge at t = {t0 + failed * h:.6g} s"
            )
        return history


def cavity_stepper(law, sphere, valves, windkessel, atrial, period_s, context, law_objects=False):
    """The compiled cavity when the law allows it (and ``law_objects`` is false), else the
    law-object cavity (``law.activation`` already periodic, a :class:`PeriodicActivation`)."""
    compiled = (
        None
        if law_objects
        else _CompiledCavity.of(law, sphere, valves, windkessel, atrial, period_s)
    )
    return (
        compiled
        if compiled is not None
        else _Cavity(law, sphere, valves, windkessel, atrial, context)
    )


def simulate_cycles(
    law: MuscleLaw,
    sphere: Sphere,
    valves: Valves,
    windkessel: Windkessel,
    atrial: PeriodicPressure,
    period_s: float,
    time_step_s: float,
    max_cycles: int,
    tolerance: float,
    initial_arterial_pressure_pa: float,
    source=None,
    law_objects: bool = False,
    accelerate: bool = False,
) -> CavityResult:
    """Run beats until the state at the start of a beat changes by less than ``tolerance``
    (relative, on V, Par and Pd); raises :class:`ConvergenceError` after ``max_cycles``.
    ``accelerate``: after every beat, a Newton step on the distal Windkessel's slow mode
    (:func:`distal_newton_shift`) moves the arterial pressures towards their periodic values; the
    periodic beat is the same (the shift vanishes there), reached in fewer beats when Rd Cd is long.
    ``law_objects`` steps on the law objects even when the compiled beat applies (the reference
    the tests and the benchmark compare with). BLAS runs on one thread (the 9 x 9 Newton systems
    gain nothing from threads)."""
    with one_blas_thread():
        return _cycles(
            law,
            sphere,
            valves,
            windkessel,
            atrial,
            period_s,
            time_step_s,
            max_cycles,
            tolerance,
            initial_arterial_pressure_pa,
            source,
            law_objects,
            accelerate,
        )


#: largest multiplier of the slow mode the Newton step of :func:`distal_newton_shift` assumes
MAX_SLOW_MULTIPLIER = 0.98


def distal_newton_shift(
    start_pa: float,
    end_pa: float,
    previous: tuple[float, float] | None,
    windkessel: Windkessel,
    period_s: float,
) -> float:
    """The shift of the arterial pressures that a Newton step on the distal compartment's slow mode
    adds after a beat that took Pd from ``start_pa`` to ``end_pa`` (``previous``: the last beat's
    (start, end), or None).

    Over one beat the distal pressure maps its start P to F(P); the fixed point is
    P* = F(P) + (F(P) - P) q / (1 - q) from the beat's end, q = dF/dP. For the distal RC alone,
    time constant tau = Rd Cd fed by a periodic aortic flow, q = exp(-T / tau); the afterload's
    effect on the stroke volume lowers it, so after the first beat q is the secant of F through the
    last two beats, clipped to [0, :data:`MAX_SLOW_MULTIPLIER`]. From the config's initial pressure
    a tau of several beats otherwise takes ~tau/T ln(1/tolerance) beats (over 150 to 1e-7 with
    Rd Cd = 6 s and T = 0.8 s). The proximal compartment (Rp Cp of tens of ms) relaxes
    within a beat."""
    q = float(np.exp(-period_s / (windkessel.Rd_pa_s_m3 * windkessel.Cd_m3_per_pa)))
    if previous is not None and start_pa != previous[0]:
        q = (end_pa - previous[1]) / (start_pa - previous[0])
    q = min(max(q, 0.0), MAX_SLOW_MULTIPLIER)
    return (end_pa - start_pa) * q / (1.0 - q)


def rest_displacement_m(law: MuscleLaw, sphere: Sphere, pressure_pa: float) -> float:
    """The passive sphere's radial displacement at rest under ``pressure_pa`` (the beat's start),
    between 0 and R0 (a volume 8 times the stress-free one). A law or restraint that holds the
    pressure in no such state (e.g. a passive scale near zero with a pressure that never balances)
    raises :class:`ConvergenceError`, which a fit treats as a parameter set it cannot run."""

    def balance(y: float) -> float:
        return float(static_pressure(law, sphere, y) + sphere.external_pressure_pa(y) - pressure_pa)

    low, high = balance(0.0), balance(sphere.radius_m)
    if not (np.isfinite(low) and np.isfinite(high)) or low * high > 0:
        raise ConvergenceError(
            "0D cavity: no rest state of the passive sphere at the atrial "
            f"pressure {pressure_pa:.4g} Pa (wall pressure "
            f"minus it {low:.4g} Pa at the stress-free radius, {high:.4g} Pa at twice it)"
        )
    return float(brentq(balance, 0.0, sphere.radius_m))


def _cycles(
    law,
    sphere,
    valves,
    windkessel,
    atrial,
    period_s,
    time_step_s,
    max_cycles,
    tolerance,
    initial_arterial_pressure_pa,
    source,
    law_objects,
    accelerate=False,
):
    check_circulation(windkessel, valves, atrial, period_s, source)
    law = dataclasses.replace(law, activation=PeriodicActivation(law.activation, period_s))
    pat0 = float(atrial(0.0))
    y0 = rest_displacement_m(law, sphere, pat0)
    e0 = 0.5 * ((1.0 + y0 / sphere.radius_m) ** 2 - 1.0)
    w0, _ = law.relaxation.m0(np.array([[e0]]))
    context = TwitchContext(np.array([np.nan]), np.array([np.nan]), np.array([e0]))
    cavity = cavity_stepper(law, sphere, valves, windkessel, atrial, period_s, context, law_objects)
    X = np.array(
        [
            y0,
            0.0,
            e0,
            0.0,
            0.0,
            float(w0[0, 0]),
            initial_arterial_pressure_pa,
            initial_arterial_pressure_pa,
            pat0,
        ]
    )
    steps = int(round(period_s / time_step_s))
    h = period_s / steps
    state = np.array([X, X, X])  # X_n, X_n-1, X_n-2
    history = (
        0  # steps taken: backward Euler first, then BDF2; quadratic predictor from the third step
    )
    changes: list[float] = []
    previous = None  # the last beat's distal pressures (start, end), for accelerate
    for cycle in range(1, max_cycles + 1):
        start = state[0].copy()
        record = np.empty((steps + 1, 9))
        flows = np.zeros((steps + 1, 2))
        record[0] = start
        history = cavity.beat(state, history, (cycle - 1) * period_s, h, record, flows)
        flows[0] = valves.flows(record[0, 8], record[0, 6], pat0)
        volume = sphere.volume_m3(record[:, 0])
        X = state[0]
        change = max(
            abs(volume[-1] - volume[0]) / volume[0],
            abs(X[6] - start[6]) / abs(start[6]),
            abs(X[7] - start[7]) / abs(start[7]),
        )
        changes.append(float(change))
        if change < tolerance:
            return _result(record, flows, volume, h, atrial, cycle, changes, sphere)
        if accelerate:  # the same shift of every history state keeps BDF2's differences
            shift = distal_newton_shift(
                float(start[7]), float(X[7]), previous, windkessel, period_s
            )
            previous = (float(start[7]), float(X[7]))
            state[:, 6:8] += shift
    raise ConvergenceError(
        f"{source or 'config'}: cavity0d.max_cycles: no periodic steady state after "
        f"{max_cycles} cycles (last relative change {changes[-1]:.3g} > tolerance {tolerance:g})"
    )


def _result(record, flows, volume, h, atrial, cycles, changes, sphere) -> CavityResult:
    time_s = np.arange(record.shape[0]) * h
    q_out, q_in = flows[:, 0], flows[:, 1]
    phase = np.empty(time_s.size, dtype=np.int8)
    previous = FILLING
    for k in range(time_s.size):
        if q_in[k] > 0:
            current = FILLING
        elif q_out[k] > 0:
            current = EJECTION
        else:
            current = (
                ISOVOLUMIC_CONTRACTION
                if previous in (FILLING, ISOVOLUMIC_CONTRACTION)
                else ISOVOLUMIC_RELAXATION
            )
        phase[k] = previous = current
    R0 = sphere.radius_m
    outflow = 4.0 * np.pi * R0**2 * (1.0 + record[:, 0] / R0) ** 2 * record[:, 1]
    return CavityResult(
        time_s=time_s,
        volume_m3=volume,
        outflow_m3_s=-outflow,
        aortic_flow_m3_s=q_out,
        mitral_flow_m3_s=q_in,
        ventricular_pressure_pa=record[:, 8],
        arterial_pressure_pa=record[:, 6],
        distal_pressure_pa=record[:, 7],
        atrial_pressure_pa=atrial(time_s),
        phase=phase,
        cycles_to_steady_state=cycles,
        cycle_changes=tuple(changes),
    )


def cavity_from_config(section: dict, source=None):
    """(sphere, valves, windkessel, atrial pressure) from config ``cavity0d``
    (units in the keys)."""
    try:
        geometry, valves, circulation, atrial = (
            section[k] for k in ("geometry", "valves", "circulation", "atrial_pressure")
        )
        restraint = PericardialRestraint(
            **{key: float(value) for key, value in section.get("pericardial_restraint", {}).items()}
        )
        sphere = Sphere(
            float(geometry["radius_m"]),
            float(geometry["thickness_m"]),
            float(geometry["density_kg_m3"]),
            restraint,
        )
        valve = Valves(
            float(valves["aortic_resistance_pa_s_m3"]),
            float(valves["mitral_resistance_pa_s_m3"]),
            float(valves.get("mitral_regurgitant_conductance_m3_per_pa_s", 0.0)),
        )
        windkessel = Windkessel(
            *(
                float(circulation[k])
                for k in ("Cp_m3_per_pa", "Rp_pa_s_m3", "Cd_m3_per_pa", "Rd_pa_s_m3", "Pvs_pa")
            )
        )
        pressure = PeriodicPressure(
            tuple(float(t) for t in atrial["time_s"]),
            tuple(float(p) for p in atrial["pressure_pa"]),
        )
    except KeyError as error:
        raise InputError(source, f"cavity0d.{error.args[0]}", "missing") from None
    if not (sphere.radius_m > 0 and sphere.thickness_m > 0):
        raise InputError(source, "cavity0d.geometry", "radius_m and thickness_m must be > 0")
    return sphere, valve, windkessel, pressure


#: plausible ranges of the 0D settings, from mouse to large-mammal hearts, as key: (low, high,
#: unit, the likely mistake); a value outside is a unit mistake far more often than a heart. Cavity
#: radius 1-100 mm, wall 0.1-50 mm, heart rate 12-1200 beats/min, active stress 1 kPa-10 MPa,
#: peak atrial pressure 0.4-75 mmHg, Windkessel time constants Rp Cp 0.1 ms-1 s and
#: Rd Cd 50 ms-20 s.
PLAUSIBLE_CAVITY = {
    "geometry.radius_m": (1e-3, 0.1, "m", "mm instead of m?"),
    "geometry.thickness_m": (1e-4, 0.05, "m", "mm instead of m?"),
    "period_s": (0.05, 5.0, "s", "ms instead of s?"),
    "sigma0_pa": (1e3, 1e7, "Pa", "kPa or MPa instead of Pa?"),
    "atrial_pressure.pressure_pa": (50.0, 1e4, "Pa at its peak", "mmHg or kPa instead of Pa?"),
    "circulation.Rp_pa_s_m3": (1e-4, 1.0, "s of Rp Cp", "Rp or Cp in another unit?"),
    "circulation.Rd_pa_s_m3": (0.05, 20.0, "s of Rd Cd", "Rd or Cd in another unit?"),
}


#: the fewest BDF2 steps per beat the 0D settings accept
MIN_BEAT_STEPS = 50


def check_cavity_settings(config: dict, source=None) -> None:
    """Before any work (the workflow calls it before the first job): the config's ``cavity0d``
    section builds a sphere, valves, a Windkessel and a periodic atrial pressure, and its
    magnitudes are those of a heart (:data:`PLAUSIBLE_CAVITY`), its time step resolves the beat
    (:data:`MIN_BEAT_STEPS`). One-line :class:`InputError` naming the key. (The PV-loop
    calibration's settings are checked with these by
    :func:`cardiocal.calibrate.cavity.check_cavity_config`.)"""
    section = config["cavity0d"]
    sphere, valves, windkessel, atrial = cavity_from_config(section, source)
    check_circulation(windkessel, valves, atrial, float(section["period_s"]), source)
    values = {
        "geometry.radius_m": sphere.radius_m,
        "geometry.thickness_m": sphere.thickness_m,
        "period_s": float(section["period_s"]),
        "sigma0_pa": float(section["sigma0_pa"]),
        "atrial_pressure.pressure_pa": max(atrial.pressure_pa),
        "circulation.Rp_pa_s_m3": windkessel.Rp_pa_s_m3 * windkessel.Cp_m3_per_pa,
        "circulation.Rd_pa_s_m3": windkessel.Rd_pa_s_m3 * windkessel.Cd_m3_per_pa,
    }
    period_s, step_s = float(section["period_s"]), float(section["time_step_s"])
    if period_s / step_s < MIN_BEAT_STEPS:
        raise InputError(
            source,
            "cavity0d.time_step_s",
            f"{step_s:g} s resolves the {period_s:g} s beat "
            f"(cavity0d.period_s) in fewer than {MIN_BEAT_STEPS} steps (ms instead of s?)",
        )
    for key, value in values.items():
        low, high, unit, mistake = PLAUSIBLE_CAVITY[key]
        if not low <= value <= high:
            raise InputError(
                source,
                f"cavity0d.{key}",
                f"{value:.3g} {unit} is outside {low:g}-{high:g}, the range of a heart ({mistake})",
            )


def run_cavity(
    section: dict, law: MuscleLaw, source=None, law_objects: bool = False, accelerate: bool = False
) -> CavityResult:
    """Simulate the configured cavity with ``law`` (whose sigma0 is replaced by
    ``cavity0d.sigma0_pa``); ``law_objects``, ``accelerate``: see :func:`simulate_cycles`."""
    from cardiocal.muscle.batch import with_parameters

    sphere, valves, windkessel, atrial = cavity_from_config(section, source)
    law = with_parameters(law, {"crossbridge.sigma0_pa": float(section["sigma0_pa"])})
    return simulate_cycles(
        law,
        sphere,
        valves,
        windkessel,
        atrial,
        float(section["period_s"]),
        float(section["time_step_s"]),
        int(section["max_cycles"]),
        float(section["steady_tolerance"]),
        float(section["initial_arterial_pressure_pa"]),
        source,
        law_objects,
        accelerate,
    )
