"""An independent 0D ventricle, and the richer truth behind the digital-phantom PV loops.

The project's 0D model (:mod:`cardiocal.reduced.cavity0d`) advances all unknowns, the ventricular
pressure among them, together by BDF2 with a monolithic Newton iteration, the valves entering as
piecewise-linear laws. This module integrates the same equations (Caruel 2013, section 2.1) by
another method: phase by phase, as an ODE in the wall and circulation states with the pressure
explicit in each phase, by scipy's adaptive Radau with the valve openings and closings located as
events. It shares only the muscle law's components (:mod:`cardiocal.muscle.laws`).

States s = (y, v, ec, kc, tau_c, w, Par, Pd). With stretch = 1 + y/R0, C = stretch^2, the cavity
volume V = 4/3 pi R0^3 stretch^3 and its rate dV/dt = A v, A = 4 pi R0^2 C, and the wall's
pressure at rest Pw = (d0/R0) Sigma_sph / stretch (Sigma_sph with the wall's rate of C):

* filling (mitral valve open): dV/dt = (Pat - Pv)/R_mi, so Pv = Pat - R_mi A v;
* ejection (aortic valve open): -dV/dt = (Pv - Par)/R_ao, so Pv = Par - R_ao A v;
* isovolumic (both closed): v = 0 and y fixed, Pv = Pw + P_ext;

and in every phase rho d0 dv/dt = (Pv - P_ext) C - (d0/R0) stretch Sigma_sph, the muscle states
of eqs. (2)-(4) with tau_c + mu dec/dt = S(e, ec), and the Windkessel of eq. (9a-b). P_ext is the
pressure of a pericardial sac (:class:`Pericardium`, the truth's; zero in the paper's model) plus
that of the sphere's own restraint (:class:`cardiocal.reduced.cavity0d.PericardialRestraint`, the
model's candidate, for the tests of its implementation). Two more effects of the 0D discrepancy
tests: a wall drag quadratic in the rate (:class:`QuadraticWallDrag`) and a regurgitant mitral
orifice (:class:`MitralOrifice`), with which no closed-mitral phase is isovolumic. A phase ends
where its valve's flow changes sign (filling, ejection: v = 0) or where Pw + P_ext reaches Par or
Pat (isovolumic). Beats repeat until the state at a beat's start changes by less than a tolerance,
as in the project's model.

The PV-loop phantom (:func:`cardiocal.synth.pv_loop`) records this model with a pericardium the
workflow's model does not have; the speed benchmark (benchmarks/cavity0d.py) runs it without one,
on the same loop as the project's model.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from cardiocal.muscle.batch import with_parameters
from cardiocal.muscle.laws import SPHERICAL, MuscleLaw, TwitchContext
from cardiocal.reduced.cavity0d import (
    PeriodicActivation,
    PeriodicPressure,
    Sphere,
    Valves,
    Windkessel,
    cavity_from_config,
    static_pressure,
)

FILLING, ISOVOLUMIC_CONTRACTION, EJECTION, ISOVOLUMIC_RELAXATION = 1, 2, 3, 4


@dataclass(frozen=True)
class Pericardium:
    """The pressure of a pericardial sac on the wall's outer surface,
    P_ext(V) = stiffness_pa (exp((V - free_volume_m3) / scale_volume_m3) - 1) for V above the free
    volume and 0 below: slack at small volumes, stiffening exponentially once the sac is filled
    (the exponential pressure-volume law of the pericardium; e.g. Smith, Chase et al. 2004)."""

    stiffness_pa: float
    free_volume_m3: float
    scale_volume_m3: float

    def pressure_pa(self, volume_m3: float) -> float:
        return self.stiffness_pa * np.expm1(
            max(volume_m3 - self.free_volume_m3, 0.0) / self.scale_volume_m3
        )


@dataclass(frozen=True)
class QuadraticWallDrag:
    """A drag of the wall quadratic in its rate of dilatation, added to Sigma_sph:
    Sigma_drag = coefficient_pa_s2 C_t |C_t| (a hidden effect of the 0D discrepancy tests: the
    model's own viscosity, and its candidate, are linear in C_t)."""

    coefficient_pa_s2: float

    def stress_pa(self, rate_per_s: float) -> float:
        return self.coefficient_pa_s2 * rate_per_s * abs(rate_per_s)


@dataclass(frozen=True)
class MitralOrifice:
    """A regurgitant mitral orifice (a hidden effect of the 0D discrepancy tests): while the valve
    is closed, blood leaks back to the atrium through an effective area A_eff by Bernoulli's orifice
    law, Q_reg = A_eff sqrt(2 (Pv - Pat) / rho_blood) (the model's candidate is linear in Pv - Pat).
    As a pressure: Pv - Pat = k Q_reg^2, k = rho_blood / (2 A_eff^2)."""

    area_m2: float
    blood_density_kg_m3: float = 1050.0

    @property
    def k_pa_s2_m6(self) -> float:
        return self.blood_density_kg_m3 / (2.0 * self.area_m2**2)


@dataclass(frozen=True)
class EventCavity:
    """The 0D ventricle of the module docstring: a muscle law on a sphere, valves, Windkessel,
    atrial pressure, heart period, and an optional pericardium and quadratic wall drag."""

    law: MuscleLaw
    sphere: Sphere
    valves: Valves
    windkessel: Windkessel
    atrial: PeriodicPressure
    period_s: float
    pericardium: Pericardium | None = None
    wall_drag: QuadraticWallDrag | None = None
    mitral_orifice: MitralOrifice | None = None


def event_cavity_from_config(
    section: dict,
    law: MuscleLaw,
    period_s: float | None = None,
    source: str | None = None,
    pericardium: Pericardium | None = None,
) -> EventCavity:
    """The event-driven ventricle of a ``cavity0d``-shaped section (geometry, valves, circulation,
    atrial pressure, a pericardial restraint if it has one, and ``sigma0_pa``, which replaces
    ``law``'s), beating with ``period_s`` (default: the section's ``period_s``)."""
    sphere, valves, windkessel, atrial = cavity_from_config(section, source)
    period = float(section["period_s"]) if period_s is None else float(period_s)
    law = with_parameters(law, {"crossbridge.sigma0_pa": float(section["sigma0_pa"])})
    return EventCavity(law, sphere, valves, windkessel, atrial, period, pericardium)


@dataclass(frozen=True)
class EventLoop:
    """The last (periodic) beat at the requested sample times, and how the solver got there."""

    time_s: np.ndarray
    volume_m3: np.ndarray
    ventricular_pressure_pa: np.ndarray
    arterial_pressure_pa: np.ndarray
    distal_pressure_pa: np.ndarray
    atrial_pressure_pa: np.ndarray
    phase: np.ndarray
    cycles_to_steady_state: int
    rhs_evaluations: int

    def metrics(self) -> dict[str, float]:
        V, P = self.volume_m3, self.ventricular_pressure_pa
        edv, esv = float(V.max()), float(V.min())
        return {
            "edv_m3": edv,
            "esv_m3": esv,
            "ejection_fraction": (edv - esv) / edv,
            "peak_pressure_pa": float(P.max()),
        }


class _Equations:
    """Right-hand sides, pressures and events of the phases (module docstring)."""

    def __init__(self, model: EventCavity, context: TwitchContext):
        self.m, self.context = model, context
        self.law = dataclasses.replace(
            model.law, activation=PeriodicActivation(model.law.activation, model.period_s)
        )
        self.evaluations = 0

    def volume(self, y: float) -> float:
        return float(self.m.sphere.volume_m3(y))

    def external(self, y: float) -> float:
        """P_ext: the truth's pericardium and the sphere's own restraint (the model's candidate)."""
        sac = 0.0 if self.m.pericardium is None else self.m.pericardium.pressure_pa(self.volume(y))
        return sac + float(self.m.sphere.external_pressure_pa(y))

    def wall(self, s: np.ndarray, t: float) -> tuple[float, np.ndarray]:
        """The wall's pressure at rest Pw and the rates of (ec, kc, tau_c, w)."""
        law, sph = self.law, self.m.sphere
        R0, d0 = sph.radius_m, sph.thickness_m
        y, v, ec, kc, tau, w = (np.array([[value]]) for value in s[:6])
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
        if self.m.wall_drag is not None:
            sigma = sigma + self.m.wall_drag.stress_pa(float(C_t[0, 0]))
        ec_t = (S - tau) / law.series.mu_pa_s
        up, um, dup, dum = law.activation.rates(np.array([[t]]), self.context, ec)
        kc_rate, tau_rate, _ = law.crossbridge.rates(kc, tau, ec, ec_t, up, um, w, dup, dum)
        w_rate, _, _ = law.relaxation.rate(w, ec)
        pw = (d0 / R0) * sigma / stretch
        return float(pw[0, 0]), np.array([ec_t[0, 0], kc_rate[0, 0], tau_rate[0, 0], w_rate[0, 0]])

    def area(self, y: float) -> float:
        return 4.0 * np.pi * self.m.sphere.radius_m**2 * (1.0 + y / self.m.sphere.radius_m) ** 2

    def pressure(self, phase: int, s: np.ndarray, t: float, pw: float | None = None) -> float:
        """Pv in ``phase`` at state ``s``. With a regurgitant orifice (:class:`MitralOrifice`) the
        closed-mitral phases are not isovolumic: the outflow -A v leaves through the orifice
        (Pv = Pat + k (A v)^2, written -k (A v)|A v| to continue smoothly through v = 0) and, in
        ejection, through the aortic valve too: (Pv - Par)/R_ao + sqrt((Pv - Pat)/k) = -A v, a
        quadratic in u = sqrt(Pv - Pat)."""
        y, v, par = s[0], s[1], s[6]
        flow = self.area(y) * v
        if phase == FILLING:
            return (
                float(self.m.atrial(t)) - self.m.valves.mitral_resistance_pa_s_m3 * self.area(y) * v
            )
        leak = self.m.mitral_orifice
        if phase == EJECTION:
            if leak is None:
                return par - self.m.valves.aortic_resistance_pa_s_m3 * self.area(y) * v
            pat, r_ao = float(self.m.atrial(t)), self.m.valves.aortic_resistance_pa_s_m3
            a, b, c = 1.0 / r_ao, 1.0 / np.sqrt(leak.k_pa_s2_m6), (pat - par) / r_ao + flow
            u = (-b + np.sqrt(max(b * b - 4.0 * a * c, 0.0))) / (2.0 * a)
            return pat + max(u, 0.0) ** 2
        if leak is not None:
            return float(self.m.atrial(t)) - leak.k_pa_s2_m6 * flow * abs(flow)
        return (self.wall(s, t)[0] if pw is None else pw) + self.external(y)

    def rhs(self, phase: int, t: float, s: np.ndarray) -> np.ndarray:
        self.evaluations += 1
        sph, wk = self.m.sphere, self.m.windkessel
        R0, d0 = sph.radius_m, sph.thickness_m
        y, v, par, pd = s[0], s[1], s[6], s[7]
        pw, muscle = self.wall(s, t)
        pv = self.pressure(phase, s, t, pw)
        stretch = 1.0 + y / R0
        if phase in (FILLING, EJECTION) or self.m.mitral_orifice is not None:
            # (Pv - P_ext) C - (d0/R0) stretch Sigma = C (Pv - P_ext - Pw)
            dy, dv = v, stretch**2 * (pv - self.external(y) - pw) / (sph.density_kg_m3 * d0)
        else:
            dy, dv = 0.0, 0.0
        if phase != EJECTION:
            q_out = 0.0
        elif self.m.mitral_orifice is None:
            q_out = -self.area(y) * v
        else:
            q_out = (pv - par) / self.m.valves.aortic_resistance_pa_s_m3
        dpar = (q_out - (par - pd) / wk.Rp_pa_s_m3) / wk.Cp_m3_per_pa
        dpd = ((wk.Pvs_pa - pd) / wk.Rd_pa_s_m3 - (pd - par) / wk.Rp_pa_s_m3) / wk.Cd_m3_per_pa
        return np.array([dy, dv, *muscle, dpar, dpd])

    def events(self, phase: int):
        """(event functions, the phase each one leads to) of ``phase``. With a regurgitant orifice
        the aortic valve closes where its own flow, Pv - Par, falls through 0 (the leak carries the
        rest of the outflow), and the mitral valve opens where the orifice's flow reverses (v rises
        through 0; Pv - Pat = k (A v)^2 touches 0 there without crossing it)."""
        leaky = self.m.mitral_orifice is not None
        if phase == EJECTION and leaky:

            def aortic_closing(t, s):
                return self.pressure(phase, s, t) - s[6]

            aortic_closing.terminal, aortic_closing.direction = True, -1.0  # type: ignore[attr-defined]  # scipy event attributes
            return [aortic_closing], [ISOVOLUMIC_RELAXATION]
        if phase in (FILLING, EJECTION):

            def closing(t, s):
                return s[1]

            closing.terminal, closing.direction = True, (-1.0 if phase == FILLING else 1.0)  # type: ignore[attr-defined]  # scipy event attributes
            return [closing], [
                ISOVOLUMIC_CONTRACTION if phase == FILLING else ISOVOLUMIC_RELAXATION
            ]

        def opening_aortic(t, s):
            return self.pressure(phase, s, t) - s[6]

        def opening_mitral(t, s):
            return self.pressure(phase, s, t) - float(self.m.atrial(t))

        def reversing_leak(t, s):
            return s[1]

        opening_aortic.terminal, opening_aortic.direction = True, 1.0  # type: ignore[attr-defined]  # scipy event attributes
        opening_mitral.terminal, opening_mitral.direction = True, -1.0  # type: ignore[attr-defined]  # scipy event attributes
        reversing_leak.terminal, reversing_leak.direction = True, 1.0  # type: ignore[attr-defined]  # scipy event attributes
        return [opening_aortic, reversing_leak if leaky else opening_mitral], [EJECTION, FILLING]


def simulate_event_loop(
    model: EventCavity,
    initial_arterial_pressure_pa: float,
    sample_step_s: float,
    tolerance: float = 1e-4,
    max_cycles: int = 60,
    rtol: float = 1e-8,
) -> EventLoop:
    """Beats of ``model`` from rest (the passive sphere at the atrial pressure, the arteries at
    ``initial_arterial_pressure_pa``) until the relative change of V, Par and Pd over a beat is
    below ``tolerance``; the last beat sampled every ``sample_step_s``. Raises RuntimeError if
    Radau fails or no steady state is reached in ``max_cycles`` beats."""
    sph, period = model.sphere, model.period_s
    pat0 = float(model.atrial(0.0))
    rest = _Equations(model, TwitchContext(np.array([np.nan]), np.array([np.nan]), np.array([0.0])))
    y0 = brentq(
        lambda y: static_pressure(model.law, sph, y) + rest.external(y) - pat0, 0.0, sph.radius_m
    )
    e0 = 0.5 * ((1.0 + y0 / sph.radius_m) ** 2 - 1.0)
    w0, _ = model.law.relaxation.m0(np.array([[e0]]))
    equations = _Equations(
        model, TwitchContext(np.array([np.nan]), np.array([np.nan]), np.array([e0]))
    )
    s = np.array(
        [
            y0,
            0.0,
            e0,
            0.0,
            0.0,
            float(w0[0, 0]),
            initial_arterial_pressure_pa,
            initial_arterial_pressure_pa,
        ]
    )
    phase = FILLING
    steps = int(round(period / sample_step_s))
    for cycle in range(1, max_cycles + 1):
        start_volume, start = equations.volume(s[0]), s.copy()
        t0 = (cycle - 1) * period
        samples = t0 + np.arange(steps + 1) * (period / steps)
        record, phases, s, phase = _beat(equations, s, phase, t0, t0 + period, samples, rtol)
        change = max(
            abs(equations.volume(s[0]) - start_volume) / start_volume,
            abs(s[6] - start[6]) / abs(start[6]),
            abs(s[7] - start[7]) / abs(start[7]),
        )
        if change < tolerance:
            pv = np.array(
                [
                    equations.pressure(p, x, t)
                    for p, x, t in zip(phases, record, samples, strict=True)
                ]
            )
            return EventLoop(
                time_s=samples - t0,
                volume_m3=np.array([equations.volume(y) for y in record[:, 0]]),
                ventricular_pressure_pa=pv,
                arterial_pressure_pa=record[:, 6],
                distal_pressure_pa=record[:, 7],
                atrial_pressure_pa=model.atrial(samples),
                phase=phases,
                cycles_to_steady_state=cycle,
                rhs_evaluations=equations.evaluations,
            )
    raise RuntimeError(
        "event-driven 0D ventricle: no periodic steady state "
        f"after {max_cycles} beats (last change {change:.3g})"
    )


def _beat(equations: _Equations, s, phase, t0, t1, samples, rtol):
    """Integrate one beat phase by phase; returns the states and phases at ``samples`` and the
    state and phase at ``t1``."""
    record = np.empty((samples.size, s.size))
    phases = np.empty(samples.size, dtype=np.int8)
    t = t0
    while t < t1:
        events, following = equations.events(phase)
        current = phase
        solution = solve_ivp(
            functools.partial(equations.rhs, current),
            (t, t1),
            s,
            method="Radau",
            rtol=rtol,
            atol=_atol(equations),
            events=events,
            dense_output=True,
        )
        if solution.status < 0:
            raise RuntimeError(
                f"event-driven 0D ventricle: Radau failed at t = {t:.6g} s: {solution.message}"
            )
        t_end = float(solution.t[-1])
        inside = (samples >= t) & (samples <= t_end)
        if np.any(inside):
            record[inside] = solution.sol(samples[inside]).T
            phases[inside] = current
        s = solution.y[:, -1].copy()
        if solution.status == 1:
            which = next(k for k, times in enumerate(solution.t_events) if times.size)
            phase = following[which]
            if (
                phase in (ISOVOLUMIC_CONTRACTION, ISOVOLUMIC_RELAXATION)
                and equations.m.mitral_orifice is None
            ):
                s[1] = 0.0
        t = t_end
    return record, phases, s, phase


def _atol(equations: _Equations) -> np.ndarray:
    """Absolute tolerances scaled to each state's size."""
    law, R0 = equations.law, equations.m.sphere.radius_m
    return 1e-10 * np.array(
        [R0, R0, 1.0, float(law.crossbridge.k0_pa), float(law.crossbridge.sigma0_pa), 1.0, 1e4, 1e4]
    )
