"""The 0D ventricle of Caruel et al. 2013 (section 2.1, Fig 4): a sphere with the muscle law,
pressure-driven valves and a two-stage Windkessel.

Kinematics: a sphere of radius R0 and wall thickness d0 (stress-free), radial displacement y,
C = (1 + y/R0)^2 the orthoradial dilatation (eq. 10), fibres orthoradial (tau_1 = i_phi1).
Equilibrium (end of section 2.1):

    rho d0 y_tt + (d0/R0)(1 + y/R0) Sigma_sph = Pv (1 + y/R0)^2,
    Sigma_sph = sigma_1D + 4 (1 - C^-3)(W1 + C W2) + 2 W4 + eta C_t (1 + 2 C^-6),

with sigma_1D of eq. (6) and the internal variables of eqs. (2)-(4) (:mod:`cardiocal.muscle.laws`).
Outflow (eq. 8): Q = -dV/dt = 4 pi R0^2 (1 + y/R0)^2 y_t with V = 4/3 pi R0^3 (1 + y/R0)^3, and
Q = Q_out - Q_in with the valve laws Q_out = max(Pv - Par, 0)/R_ao, Q_in = max(Pat - Pv, 0)/R_mi
(a closed valve passes no flow). Circulation, eq. (9a-b):
Cp dPar/dt + (Par - Pd)/Rp = Q_out,  Cd dPd/dt + (Pd - Par)/Rp = (Pvs - Pd)/Rd
(the arterial compartment receives the aortic flow; Q_in comes from the atrium, whose pressure
Pat(t) is a given periodic function).

All unknowns (y, y_t, ec, kc, tau_c, w, Par, Pd, Pv) advance together by BDF2 with Newton's method
on a finite-difference Jacobian (one batched residual call); the valve laws are piecewise linear,
so the phases of the cycle need no event handling. Cycles are repeated until the state at the start
of a cycle changes by less than a tolerance.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import brentq
from threadpoolctl import threadpool_limits

from cardiocal.errors import ConvergenceError, InputError
from cardiocal.muscle.laws import SPHERICAL, MuscleLaw, TwitchContext

FILLING, ISOVOLUMIC_CONTRACTION, EJECTION, ISOVOLUMIC_RELAXATION = 1, 2, 3, 4
PHASE_NAMES = {FILLING: "filling", ISOVOLUMIC_CONTRACTION: "isovolumic contraction", EJECTION: "ejection", ISOVOLUMIC_RELAXATION: "isovolumic relaxation"}
_FIELDS = ("y", "v", "ec", "kc", "tau", "w", "par", "pd", "pv")


@dataclass(frozen=True)
class Sphere:
    radius_m: float
    thickness_m: float
    density_kg_m3: float = 1000.0

    def volume_m3(self, y):
        return 4.0 / 3.0 * np.pi * (self.radius_m + y) ** 3


@dataclass(frozen=True)
class Valves:
    """Pressure-driven valves: Q_out = max(Pv - Par, 0)/R_ao, Q_in = max(Pat - Pv, 0)/R_mi."""

    aortic_resistance_pa_s_m3: float
    mitral_resistance_pa_s_m3: float

    def flows(self, pv, par, pat):
        return np.maximum(pv - par, 0.0) / self.aortic_resistance_pa_s_m3, np.maximum(pat - pv, 0.0) / self.mitral_resistance_pa_s_m3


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


def check_circulation(windkessel: Windkessel, valves: Valves, atrial: PeriodicPressure, period_s: float, source=None) -> None:
    """One-line errors for non-positive compliances or resistances and a non-periodic Pat."""
    for name in ("Cp_m3_per_pa", "Rp_pa_s_m3", "Cd_m3_per_pa", "Rd_pa_s_m3"):
        if not getattr(windkessel, name) > 0:
            raise InputError(source, f"cavity0d.circulation.{name}", f"must be > 0, got {getattr(windkessel, name)}")
    for name in ("aortic_resistance_pa_s_m3", "mitral_resistance_pa_s_m3"):
        if not getattr(valves, name) > 0:
            raise InputError(source, f"cavity0d.valves.{name}", f"must be > 0, got {getattr(valves, name)}")
    t, p = np.asarray(atrial.time_s, float), np.asarray(atrial.pressure_pa, float)
    if t.size < 2 or t.size != p.size or t[0] != 0.0 or np.any(np.diff(t) <= 0):
        raise InputError(source, "cavity0d.atrial_pressure.time_s", "must be increasing from 0 with one pressure per time")
    if not np.isclose(t[-1], period_s) or not np.isclose(p[0], p[-1]):
        raise InputError(
            source,
            "cavity0d.atrial_pressure",
            f"not periodic: it must end at the period {period_s} s (ends at {t[-1]} s) with its first pressure ({p[0]} Pa; last {p[-1]} Pa)",
        )


def static_pressure(law: MuscleLaw, sphere: Sphere, y) -> np.ndarray:
    """Pv of the passive sphere at rest: Pv = (d0/R0) Sigma_sph / (1 + y/R0), sigma_1D = 0."""
    stretch = 1.0 + np.asarray(y, float) / sphere.radius_m
    stress, _ = law.passive_stress(SPHERICAL, np.atleast_2d(stretch**2))
    return (sphere.thickness_m / sphere.radius_m) * stress.reshape(stretch.shape) / stretch


class _Cavity:
    def __init__(self, law, sphere, valves, windkessel, atrial, context):
        self.law, self.sphere, self.valves, self.wk, self.atrial, self.context = law, sphere, valves, windkessel, atrial, context
        R0 = sphere.radius_m
        self.scale = np.array([R0, R0, 1.0, float(law.crossbridge.k0_pa), float(law.crossbridge.sigma0_pa), 1.0, 1e4, 1e4, 1e4])
        self.residual_scale = np.array([R0, 1e4, 1e4, 1e4, 1e4, 1.0, 1e-4, 1e-4, 1e-4])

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
        sigma = S * (1.0 + 2.0 * ec) / (1.0 + 2.0 * e) + law.passive_stress(SPHERICAL, C)[0] + law.viscous_stress(SPHERICAL, C, C_t)[0]
        up, um, dup, dum = law.activation.rates(t, self.context, ec)
        kc_rate, tau_rate, _ = law.crossbridge.rates(kc, tau, ec, ec_t, up, um, w, dup, dum)
        w_rate, _, _ = law.relaxation.rate(w, ec)
        q_out, q_in = self.valves.flows(pv, par, self.atrial(t))
        R = np.concatenate(
            [
                y_t - v,
                sph.density_kg_m3 * d0 * v_t + (d0 / R0) * stretch * sigma - pv * C,
                tau + law.series.mu_pa_s * ec_t - S,
                kc_t - kc_rate,
                tau_t - tau_rate,
                w_t - w_rate,
                wk.Cp_m3_per_pa * par_t + (par - pd) / wk.Rp_pa_s_m3 - q_out,
                wk.Cd_m3_per_pa * pd_t + (pd - par) / wk.Rp_pa_s_m3 - (wk.Pvs_pa - pd) / wk.Rd_pa_s_m3,
                4.0 * np.pi * R0**2 * C * v + q_out - q_in,
            ],
            axis=1,
        )
        return R / self.residual_scale, q_out[:, 0], q_in[:, 0]

    def step(self, X_n, X_nm1, h, use_bdf2, t_new, guess):
        """One BDF2 (or backward Euler) step from the predictor ``guess``; returns X and the valve flows."""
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
            # the finite-difference Jacobian is exact to ~1e-7, so the next update would be ~1e-7 of this one
            if np.all(np.abs(dX) <= 1e-7 * self.scale):
                q_out, q_in = self.valves.flows(X[8], X[6], self.atrial(t_new))
                return X, float(q_out), float(q_in)
        raise ConvergenceError(f"0D cavity: Newton did not converge at t = {t_new:.6g} s")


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
) -> CavityResult:
    """Run beats until the state at the start of a beat changes by less than ``tolerance``
    (relative, on V, Par and Pd); raises :class:`ConvergenceError` after ``max_cycles``.
    BLAS runs on one thread (the 9 x 9 Newton systems gain nothing from threads)."""
    with threadpool_limits(limits=1, user_api="blas"):
        return _cycles(law, sphere, valves, windkessel, atrial, period_s, time_step_s, max_cycles, tolerance, initial_arterial_pressure_pa, source)


def _cycles(law, sphere, valves, windkessel, atrial, period_s, time_step_s, max_cycles, tolerance, initial_arterial_pressure_pa, source):
    check_circulation(windkessel, valves, atrial, period_s, source)
    law = dataclasses.replace(law, activation=PeriodicActivation(law.activation, period_s))
    pat0 = float(atrial(0.0))
    y0 = brentq(lambda y: static_pressure(law, sphere, y) - pat0, 0.0, sphere.radius_m)
    e0 = 0.5 * ((1.0 + y0 / sphere.radius_m) ** 2 - 1.0)
    w0, _ = law.relaxation.m0(np.array([[e0]]))
    context = TwitchContext(np.array([np.nan]), np.array([np.nan]), np.array([e0]))
    cavity = _Cavity(law, sphere, valves, windkessel, atrial, context)
    X = np.array([y0, 0.0, e0, 0.0, 0.0, float(w0[0, 0]), initial_arterial_pressure_pa, initial_arterial_pressure_pa, pat0])
    steps = int(round(period_s / time_step_s))
    h = period_s / steps
    X_prev = X_prev2 = X.copy()
    history = 0  # steps taken: backward Euler first, then BDF2; quadratic predictor from the third step
    changes: list[float] = []
    for cycle in range(1, max_cycles + 1):
        start = X.copy()
        record = np.empty((steps + 1, 9))
        flows = np.zeros((steps + 1, 2))
        record[0] = X
        for k in range(1, steps + 1):
            guess = 3.0 * X - 3.0 * X_prev + X_prev2 if history >= 2 else (2.0 * X - X_prev if history == 1 else X)
            X_new, q_out, q_in = cavity.step(X, X_prev, h, history >= 1, (cycle - 1) * period_s + k * h, guess)
            X_prev2, X_prev, X = X_prev, X, X_new
            history += 1
            record[k], flows[k] = X, (q_out, q_in)
        flows[0] = cavity.valves.flows(record[0, 8], record[0, 6], pat0)
        volume = sphere.volume_m3(record[:, 0])
        change = max(abs(volume[-1] - volume[0]) / volume[0], abs(X[6] - start[6]) / abs(start[6]), abs(X[7] - start[7]) / abs(start[7]))
        changes.append(float(change))
        if change < tolerance:
            return _result(record, flows, volume, h, atrial, cycle, changes, sphere)
    raise ConvergenceError(
        f"{source or 'config'}: cavity0d.max_cycles: no periodic steady state after {max_cycles} cycles "
        f"(last relative change {changes[-1]:.3g} > tolerance {tolerance:g})"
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
            current = ISOVOLUMIC_CONTRACTION if previous in (FILLING, ISOVOLUMIC_CONTRACTION) else ISOVOLUMIC_RELAXATION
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
    """(sphere, valves, windkessel, atrial pressure) from config ``cavity0d`` (units in the keys)."""
    try:
        geometry, valves, circulation, atrial = (section[k] for k in ("geometry", "valves", "circulation", "atrial_pressure"))
        sphere = Sphere(float(geometry["radius_m"]), float(geometry["thickness_m"]), float(geometry["density_kg_m3"]))
        valve = Valves(float(valves["aortic_resistance_pa_s_m3"]), float(valves["mitral_resistance_pa_s_m3"]))
        windkessel = Windkessel(*(float(circulation[k]) for k in ("Cp_m3_per_pa", "Rp_pa_s_m3", "Cd_m3_per_pa", "Rd_pa_s_m3", "Pvs_pa")))
        pressure = PeriodicPressure(tuple(float(t) for t in atrial["time_s"]), tuple(float(p) for p in atrial["pressure_pa"]))
    except KeyError as error:
        raise InputError(source, f"cavity0d.{error.args[0]}", "missing") from None
    if not (sphere.radius_m > 0 and sphere.thickness_m > 0):
        raise InputError(source, "cavity0d.geometry", "radius_m and thickness_m must be > 0")
    return sphere, valve, windkessel, pressure


def run_cavity(section: dict, law: MuscleLaw, source=None) -> CavityResult:
    """Simulate the configured cavity with ``law`` (whose sigma0 is replaced by ``cavity0d.sigma0_pa``)."""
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
    )


def write_cavity(result: CavityResult, h5_path, json_path, meta) -> dict:
    """``<set>.h5`` (traces of the periodic cycle, with units) and ``<set>.json`` (the metrics)."""
    from cardiocal.io import atomic_hdf5, put_dataset, write_json

    with atomic_hdf5(h5_path, meta) as handle:
        for name, units, values in (
            ("time_s", "s", result.time_s),
            ("volume_m3", "m^3", result.volume_m3),
            ("outflow_m3_s", "m^3/s", result.outflow_m3_s),
            ("aortic_flow_m3_s", "m^3/s", result.aortic_flow_m3_s),
            ("mitral_flow_m3_s", "m^3/s", result.mitral_flow_m3_s),
            ("ventricular_pressure_pa", "Pa", result.ventricular_pressure_pa),
            ("arterial_pressure_pa", "Pa", result.arterial_pressure_pa),
            ("distal_pressure_pa", "Pa", result.distal_pressure_pa),
            ("atrial_pressure_pa", "Pa", result.atrial_pressure_pa),
        ):
            put_dataset(handle, name, values, units)
        put_dataset(handle, "phase", result.phase, "1", "; ".join(f"{k} {v}" for k, v in PHASE_NAMES.items()))
        put_dataset(handle, "cycle_changes", np.array(result.cycle_changes), "1", "relative change of the state over each cycle")
    metrics = result.metrics()
    write_json(json_path, metrics, meta)
    return metrics
