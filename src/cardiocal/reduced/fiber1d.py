"""The 1D fibre model of Caruel et al. 2013 (section 2.2) and the papillary-muscle
protocol of Fig 2.

Geometry: a cylinder of radius R0 and length L0 along x, fixed at x = 0, loaded by F_tip at x = L0.
Kinematics: C = (1 + y')^2 (incompressible, radial stress eliminated, eq. 14), e = (C - 1)/2.
Equilibrium (end of section 2.2):

    int_0^L0 [ rho y_tt y* + Sigma_xx (1 + y') y*' ] dx = F_tip / (pi R0^2) y*(L0),

Sigma_xx = sigma_1D + 2 dW_e/dC + eta q(C) C_t / 2 (eq. 15 and the expression after it), with the
internal variables (ec, kc, tau_c, w) of eqs. (2)-(4) at the quadrature point of each element.

Discretisation: N linear elements (one quadrature point each, lumped mass), all unknowns
(nodal y and v = y_t, element ec, kc, tau_c, w) advanced together by a fixed-step implicit BDF2
scheme (backward Euler on the first step and after each event) with Newton's method on the
analytic Jacobian. The time axis is shared by every twitch of a batch, so many twitches (and many
parameter sets) advance in one vectorised call.

Protocol (Fig 2): (a) passive equilibrium under the preload F_p gives L_p (solved, not simulated);
(b) from the stimulus at t = 0 the tip is clamped at L_p until F_tip reaches the afterload F_a;
(c) isotonic: F_tip = F_a while the fibre shortens and re-lengthens; (d) the clamp is put back
when the length returns to L_p. The switching times are located inside a time step by
regula falsi on the event function, and the step is split there.

The re-clamp (c) -> (d) is an inelastic impact: the lever stops the re-lengthening tip (lumped
mass m_N = rho A h / 2) at once, so the tip velocity jumps from v_e to 0 at the located event and
the clamp takes the impulse m_N v_e, a Dirac delta in its reaction that has no value at any
sample time (the paper's specimen, m_N = 13 mg, re-lengthens at v_e = 17-30 mm/s in the shipped
twitches: 2-4e-7 N s, about one force-noise SD, 0.3 mN, if a transducer spread it over a 1 ms
sample). The event sets v_N = 0 in the state it restarts from, and the recorded reaction is its
regular part A P_N + m_N v_N,t of the clamped motion. Integrated
instead through the rest h_r of the step, the jump put m_N v_e / h_r into the first clamped
sample: unbounded as the event nears a grid time (-3e8 mN at h_r = 1e-12 s), a jump of that
sample whenever a parameter moved the event across a grid time.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cardiocal.errors import ConvergenceError
from cardiocal.muscle.batch import take
from cardiocal.muscle.laws import UNIAXIAL, MuscleLaw, TwitchContext, column
from cardiocal.reduced.fiber1d_compiled import compiled_arguments, compiled_protocol
from cardiocal.threads import one_blas_thread

#: phase codes of the protocol of Fig 2 (phase (a) is the initial state)
ISOMETRIC_CONTRACTION, ISOTONIC, ISOMETRIC_RELAXATION = 1, 2, 3
PHASE_NAMES = {
    ISOMETRIC_CONTRACTION: "isometric (b)",
    ISOTONIC: "isotonic (c)",
    ISOMETRIC_RELAXATION: "isometric (d)",
}

_FIELDS = ("y", "v", "ec", "kc", "tau", "w")
_EVENT_ITERATIONS = 4
_NEWTON_TOL = 1e-5


@dataclass(frozen=True)
class Fiber:
    """The specimen: unloaded length L0 and radius R0 (m), N elements along x, density (kg/m^3)."""

    length_m: float
    radius_m: float
    elements: int = 1
    density_kg_m3: float = 1000.0

    @property
    def area_m2(self) -> float:
        return float(np.pi * self.radius_m**2)


@dataclass(frozen=True)
class Protocol:
    """One twitch per batch member: preload and afterload (N; ``inf`` = fully isometric twitch),
    simulated from the stimulus at t = 0 to ``duration_s`` with step ``time_step_s``."""

    preload_n: np.ndarray
    afterload_n: np.ndarray
    duration_s: float
    time_step_s: float

    @property
    def time_s(self) -> np.ndarray:
        steps = int(round(self.duration_s / self.time_step_s))
        return np.arange(steps + 1) * self.time_step_s


@dataclass(frozen=True)
class TwitchSimulation:
    """Traces on ``time_s`` (shape (T,)), one row per batch member.

    ``length_m``, ``force_n`` (the force the lever applies: the clamp reaction in isometric phases,
    F_a in the isotonic phase), ``phase`` (codes above); ``strain``, ``ec``, ``kc_pa``,
    ``tau_c_pa``, ``w`` of the element at the tip; ``preload_length_m`` and
    ``preload_strain`` of phase (a).
    """

    time_s: np.ndarray
    length_m: np.ndarray
    force_n: np.ndarray
    phase: np.ndarray
    strain: np.ndarray
    ec: np.ndarray
    kc_pa: np.ndarray
    tau_c_pa: np.ndarray
    w: np.ndarray
    preload_length_m: np.ndarray
    preload_strain: np.ndarray


def passive_stretch(law: MuscleLaw, fiber: Fiber, preload_n: np.ndarray) -> np.ndarray:
    """Stretch lambda_p of the passive equilibrium A0 lambda 2 dW_e/dC (lambda^2) = F_p (phase (a)),
    by Newton's method safeguarded with bisection on [1, 3]."""
    force = np.asarray(preload_n, dtype=float)
    low, high = np.ones_like(force), np.full_like(force, 3.0)
    stretch = np.full_like(force, 1.05)
    for _ in range(100):
        stress, slope = law.passive_stress(UNIAXIAL, column(stretch**2))
        stress, slope = stress[:, 0], slope[:, 0]
        residual = fiber.area_m2 * stretch * stress - force
        low = np.where(residual < 0, stretch, low)
        high = np.where(residual >= 0, stretch, high)
        derivative = fiber.area_m2 * (stress + 2.0 * stretch**2 * slope)
        step = np.where(
            derivative > 0, -residual / np.where(derivative > 0, derivative, 1.0), np.inf
        )
        candidate = stretch + step
        bad = ~((candidate > low) & (candidate < high))
        candidate = np.where(bad, 0.5 * (low + high), candidate)
        if np.all(np.abs(candidate - stretch) < 1e-14):
            return candidate
        stretch = candidate
    raise ConvergenceError(
        f"passive equilibrium under the preload: no convergence (preloads {force} N)"
    )


class _Stepper:
    """Residual, analytic Jacobian and Newton solve of one implicit step for a batch of twitches."""

    def __init__(self, law: MuscleLaw, fiber: Fiber, context: TwitchContext, y_preload: np.ndarray):
        self.law, self.fiber, self.context = law, fiber, context
        n = fiber.elements
        self.n = n
        self.h = fiber.length_m / n
        self.area = fiber.area_m2
        mass = np.full(n, fiber.density_kg_m3 * self.area * self.h)
        mass[-1] *= 0.5
        self.mass = mass
        self.offset = {name: k * n for k, name in enumerate(_FIELDS)}
        k0 = float(np.max(law.crossbridge.k0_pa))
        sigma0 = float(np.max(law.crossbridge.sigma0_pa))
        self.scale = np.concatenate(
            [
                np.full(n, fiber.length_m),
                np.full(n, fiber.length_m),
                np.ones(n),
                np.full(n, k0),
                np.full(n, sigma0),
                np.ones(n),
            ]
        )
        self.y_preload = y_preload
        self._patterns: dict = {}

    def _pattern(self, blocks):
        """Flat indices into the (m, m) Jacobian of the blocks, computed once and cached."""
        if len(blocks) not in self._patterns:  # the block list of a given N is always the same
            key = tuple((r, c, k) for r, c, k, _ in blocks)
            n, m, o = self.n, 6 * self.n, self.offset
            idx = np.arange(n)
            where = {"diag": (idx, idx), "lower": (idx[1:], idx[:-1]), "upper": (idx[:-1], idx[1:])}
            flat = [(o[r] + where[k][0]) * m + o[c] + where[k][1] for r, c, k in key]
            every = np.concatenate(flat)
            if np.unique(every).size != every.size:
                raise AssertionError("Jacobian pattern has repeated entries")
            self._patterns[len(blocks)] = flat
        return self._patterns[len(blocks)]

    def split(self, X):
        n = self.n
        return [X[..., k * n : (k + 1) * n] for k in range(len(_FIELDS))]

    def residual(self, X, c0, H, time_s, phase, afterload, members, jacobian=True):
        """Residual of the implicit step (and its Jacobian) for the batch rows ``members``."""
        law, n, h, area = self.law, self.n, self.h, self.area
        if members.size == self.context.preload_n.size:
            context, batch_law = self.context, law
        else:
            context = TwitchContext(
                *(
                    getattr(self.context, name)[members]
                    for name in ("preload_n", "afterload_n", "preload_strain")
                )
            )
            batch_law = take(law, members)
        y, v, ec, kc, tau, w = self.split(X)
        Xdot = c0[:, None] * X + H
        y_t, v_t, ec_t, kc_t, tau_t, w_t = self.split(Xdot)
        zeros = np.zeros((X.shape[0], 1))
        if n == 1:
            y_left = v_left = 0.0
        else:
            y_left = np.concatenate([zeros, y[:, :-1]], axis=1)
            v_left = np.concatenate([zeros, v[:, :-1]], axis=1)
        stretch = 1.0 + (y - y_left) / h
        stretch_t = (v - v_left) / h
        C = stretch**2
        C_t = 2.0 * stretch * stretch_t
        e = 0.5 * (C - 1.0)

        S, S_e, S_ec = batch_law.series.stress(e, ec)
        g = (1.0 + 2.0 * ec) / (1.0 + 2.0 * e)
        active = S * g
        active_e = S_e * g - 2.0 * active / (1.0 + 2.0 * e)
        active_ec = S_ec * g + 2.0 * S / (1.0 + 2.0 * e)
        passive, passive_C = batch_law.passive_stress(UNIAXIAL, C)
        viscous, viscous_C, viscous_Ct = batch_law.viscous_stress(UNIAXIAL, C, C_t)
        sigma = active + passive + viscous
        P = stretch * sigma
        dsigma_dstretch = (
            active_e * stretch
            + (passive_C + viscous_C) * 2.0 * stretch
            + viscous_Ct * 2.0 * stretch_t
        )
        P_stretch = sigma + stretch * dsigma_dstretch
        P_stretch_t = stretch * viscous_Ct * 2.0 * stretch
        P_ec = stretch * active_ec

        u_plus, u_minus, du_plus, du_minus = batch_law.activation.rates(time_s, context, ec)
        kc_rate, tau_rate, xb = batch_law.crossbridge.rates(
            kc, tau, ec, ec_t, u_plus, u_minus, w, du_plus, du_minus
        )
        w_rate, w_rate_w, w_rate_ec = batch_law.relaxation.rate(w, ec)
        mu = column(batch_law.series.mu_pa_s)

        tip_isometric = phase != ISOTONIC
        P_right = np.concatenate([P[:, 1:], zeros], axis=1) if n > 1 else 0.0
        R_y = y_t - v
        R_v = self.mass * v_t + area * (P - P_right)
        R_v[:, -1] -= np.where(tip_isometric, 0.0, afterload)
        R_y[:, -1] = np.where(tip_isometric, y[:, -1] - self.y_preload[members], R_y[:, -1])
        R_v[:, -1] = np.where(tip_isometric, v[:, -1], R_v[:, -1])
        R = np.concatenate(
            [R_y, R_v, tau + mu * ec_t - S, kc_t - kc_rate, tau_t - tau_rate, w_t - w_rate], axis=1
        )
        force = np.where(tip_isometric, area * P[:, -1] + self.mass[-1] * v_t[:, -1], afterload)
        if not jacobian:
            return R, force

        B, m = X.shape
        c = c0[:, None]
        a, b = P_stretch / h, P_stretch_t / h
        a_right = np.concatenate([a[:, 1:], zeros], axis=1) if n > 1 else 0.0
        b_right = np.concatenate([b[:, 1:], zeros], axis=1) if n > 1 else 0.0
        blocks = [
            ("y", "y", "diag", c),
            ("y", "v", "diag", -1.0),
            # nodal balance area (P_i - P_{i+1}); P_i depends on nodes i (+), i-1 (-) and on ec_i
            ("v", "y", "diag", area * (a + a_right)),
            ("v", "v", "diag", self.mass * c + area * (b + b_right)),
            ("v", "ec", "diag", area * P_ec),
            # series element (4)
            ("ec", "tau", "diag", 1.0),
            ("ec", "ec", "diag", mu * c - S_ec),
            ("ec", "y", "diag", -S_e * stretch / h),
            # cross-bridges (3a-b)
            ("kc", "kc", "diag", c - xb[("kc", "kc")]),
            ("kc", "w", "diag", -xb[("kc", "w")]),
            ("kc", "ec", "diag", -xb[("kc", "ec")]),
            ("tau", "tau", "diag", c - xb[("tau", "tau")]),
            ("tau", "w", "diag", -xb[("tau", "w")]),
            ("tau", "kc", "diag", -xb[("tau", "kc")]),
            ("tau", "ec", "diag", -xb[("tau", "ec")] - xb[("tau", "ec_dot")] * c),
            # relaxation variable (2)
            ("w", "w", "diag", c - w_rate_w),
            ("w", "ec", "diag", -w_rate_ec),
        ]
        if n > 1:
            blocks += [
                ("v", "y", "lower", -area * a[:, 1:]),
                ("v", "v", "lower", -area * b[:, 1:]),
                ("v", "y", "upper", -area * a[:, 1:]),
                ("v", "v", "upper", -area * b[:, 1:]),
                ("v", "ec", "upper", -area * P_ec[:, 1:]),
                ("ec", "y", "lower", (S_e * stretch / h)[:, 1:]),
            ]
        J = np.zeros((B, m * m))
        for flat, (*_, values) in zip(self._pattern(blocks), blocks, strict=True):
            J[:, flat] = values
        J = J.reshape(B, m, m)
        # clamped tip: y_N = y_p, v_N = 0
        tip = np.flatnonzero(tip_isometric)
        if tip.size:
            for name in ("y", "v"):
                row = self.offset[name] + n - 1
                J[tip, row, :] = 0.0
                J[tip, row, row] = 1.0
        # gradient of the clamp reaction area P_N + m_N v_N,t (zero in the isotonic phase)
        o = self.offset
        dforce = np.zeros((B, m))
        dforce[:, o["y"] + n - 1] = area * a[:, -1]
        dforce[:, o["v"] + n - 1] = area * b[:, -1] + self.mass[-1] * c0
        dforce[:, o["ec"] + n - 1] = area * P_ec[:, -1]
        if n > 1:
            dforce[:, o["y"] + n - 2] = -area * a[:, -1]
            dforce[:, o["v"] + n - 2] = -area * b[:, -1]
        dforce[~tip_isometric] = 0.0
        return R, force, J, dforce

    def solve(self, X_guess, c0, H, time_s, phase, afterload, members):
        X = X_guess.copy()
        for _ in range(25):
            R, force, J, dforce = self.residual(X, c0, H, time_s, phase, afterload, members)
            dX = np.linalg.solve(J, -R[..., None])[..., 0]
            X += dX
            # quadratic convergence: after an update of 1e-5 (scaled) the error is ~1e-10, and the
            # force linearised at the previous iterate is exact to the same order
            if np.all(np.abs(dX) <= _NEWTON_TOL * self.scale):
                stretch = (
                    1.0 + (X[:, self.n - 1] - (X[:, self.n - 2] if self.n > 1 else 0.0)) / self.h
                )
                return X, force + np.sum(dforce * dX, axis=1), 0.5 * (stretch**2 - 1.0)
        worst = int(members[np.argmax(np.max(np.abs(dX) / self.scale, axis=1))])
        raise ConvergenceError(
            "fiber twitch: Newton did not converge at t = "
            f"{float(np.max(time_s)):.6g} s (batch member {worst})"
        )


def simulate_twitches(
    law: MuscleLaw, fiber: Fiber, protocol: Protocol, law_objects: bool = False
) -> TwitchSimulation:
    """Simulate the protocol of Fig 2 for every twitch of ``protocol`` (see the module docstring).

    Parameters of ``law`` may be arrays with one value per twitch (batch axis first). A law made of
    the components :mod:`cardiocal.reduced.fiber1d_compiled` knows, on one element, runs there
    (the same scheme in compiled code, some 50 times faster) unless ``law_objects``; any other runs
    on the law objects. Raises :class:`ConvergenceError` if a Newton solve fails. The Newton systems
    are small, so BLAS runs on one thread (threads only add overhead, and oversubscribe a
    loaded machine).
    """
    with one_blas_thread():
        return _simulate(law, fiber, protocol, law_objects)


def _simulate(
    law: MuscleLaw, fiber: Fiber, protocol: Protocol, law_objects: bool
) -> TwitchSimulation:
    preload = np.asarray(protocol.preload_n, dtype=float)
    afterload = np.asarray(protocol.afterload_n, dtype=float)
    B, n = preload.size, fiber.elements
    stretch_p = passive_stretch(law, fiber, preload)
    strain_p = 0.5 * (stretch_p**2 - 1.0)
    context = TwitchContext(preload, afterload, strain_p)
    stepper = _Stepper(law, fiber, context, (stretch_p - 1.0) * fiber.length_m)

    x_nodes = fiber.length_m * np.arange(1, n + 1) / n
    ec0 = np.repeat(strain_p[:, None], n, axis=1)
    w0, _ = law.relaxation.m0(ec0)
    X = np.concatenate(
        [
            (stretch_p - 1.0)[:, None] * x_nodes,
            np.zeros((B, n)),
            ec0,
            np.zeros((B, n)),
            np.zeros((B, n)),
            np.broadcast_to(w0, (B, n)),
        ],
        axis=1,
    )
    time_s = protocol.time_s
    compiled = (
        None if law_objects else compiled_arguments(law, n, strain_p, afterload, stepper.y_preload)
    )
    if compiled is not None:
        return _simulate_compiled(
            compiled, stepper, X, preload, stretch_p, strain_p, time_s, protocol.time_step_s
        )
    dt = protocol.time_step_s
    T = time_s.size
    record = {
        name: np.empty((B, T)) for name in ("length", "force", "strain", "ec", "kc", "tau", "w")
    }
    phases = np.empty((B, T), dtype=np.int8)
    phase = np.full(B, ISOMETRIC_CONTRACTION)
    force = preload.copy()
    everyone = np.arange(B)

    def store(k, X, force, strain):
        y, _, ec, kc, tau, w = stepper.split(X)
        record["length"][:, k] = fiber.length_m + y[:, -1]
        record["force"][:, k] = force
        record["strain"][:, k] = strain
        for name, values in (("ec", ec), ("kc", kc), ("tau", tau), ("w", w)):
            record[name][:, k] = values[:, -1]
        phases[:, k] = phase

    store(0, X, force, strain_p)
    X_prev = X.copy()
    X_prev2 = X.copy()
    smooth_steps = np.zeros(
        B, dtype=int
    )  # equal steps since the last event (quadratic predictor when >= 2)
    h_prev = np.full(B, dt)
    bdf2 = np.zeros(B, dtype=bool)

    def step(members, X_n, X_nm1, h, h_nm1, use_bdf2, t_new, guess=None):
        omega = h / h_nm1
        c0 = np.where(use_bdf2, (1.0 + 2.0 * omega) / ((1.0 + omega) * h), 1.0 / h)
        H = np.where(
            use_bdf2[:, None],
            (-(1.0 + omega)[:, None] * X_n + (omega**2 / (1.0 + omega))[:, None] * X_nm1)
            / h[:, None],
            -X_n / h[:, None],
        )
        if guess is None:
            guess = np.where(use_bdf2[:, None], X_n + (X_n - X_nm1) * omega[:, None], X_n)
        return stepper.solve(guess, c0, H, t_new, phase[members], afterload[members], members)

    def event_value(members, X_new, force_new):
        y_tip = X_new[:, n - 1]
        return np.where(
            phase[members] == ISOMETRIC_CONTRACTION,
            force_new - afterload[members],
            np.where(phase[members] == ISOTONIC, y_tip - stepper.y_preload[members], -1.0),
        )

    g_old = event_value(everyone, X, force)
    for k in range(1, T):
        t_new = np.full(B, time_s[k])
        linear = X + (X - X_prev) * (dt / h_prev)[:, None]
        quadratic = 3.0 * X - 3.0 * X_prev + X_prev2
        guess = np.where(
            (smooth_steps >= 2)[:, None], quadratic, np.where(bdf2[:, None], linear, X)
        )
        X_new, force_new, strain_new = step(
            everyone, X, X_prev, np.full(B, dt), h_prev, bdf2, t_new, guess
        )
        g_new = event_value(everyone, X_new, force_new)
        hit = np.flatnonzero((g_old < 0.0) & (g_new >= 0.0))
        h_next = np.full(B, dt)
        restart = np.zeros(B, dtype=bool)
        if hit.size:
            X_n, X_nm1 = X[hit], X_prev[hit]
            lo, g_lo = np.zeros(hit.size), g_old[hit]
            hi, g_hi = np.ones(hit.size), g_new[hit]
            no_bdf2 = np.zeros(hit.size, dtype=bool)
            for _ in range(_EVENT_ITERATIONS):
                theta = np.clip(lo - g_lo * (hi - lo) / (g_hi - g_lo), 1e-6, 1.0)
                X_e, F_e, _ = step(
                    hit, X_n, X_nm1, theta * dt, h_prev[hit], no_bdf2, time_s[k - 1] + theta * dt
                )
                g_e = event_value(hit, X_e, F_e)
                below = g_e < 0.0
                lo, g_lo = np.where(below, theta, lo), np.where(below, g_e, g_lo)
                hi, g_hi = np.where(below, hi, theta), np.where(below, g_hi, g_e)
            phase[hit] += 1
            # inelastic re-clamp (module docstring): the tip stops at the event, its
            # impulse is the clamp's
            X_e[phase[hit] == ISOMETRIC_RELAXATION, stepper.offset["v"] + n - 1] = 0.0
            rest = (1.0 - theta) * dt
            X_r, F_r, e_r = step(
                hit,
                X_e,
                X_n,
                np.maximum(rest, 1e-9 * dt),
                theta * dt,
                no_bdf2,
                np.full(hit.size, time_s[k]),
            )
            X_new[hit], force_new[hit], strain_new[hit] = X_r, F_r, e_r
            h_next[hit] = np.maximum(rest, 1e-9 * dt)
            restart[hit] = True
            g_new[hit] = event_value(hit, X_r, F_r)
            # a fresh isotonic phase starts at L = L_p: the return to L_p is looked for from below
            g_new[hit] = np.where(phase[hit] == ISOTONIC, np.minimum(g_new[hit], 0.0), g_new[hit])
        X_prev2, X_prev, X = X_prev, X, X_new
        smooth_steps = np.where(restart, 0, smooth_steps + 1)
        h_prev = h_next
        bdf2 = ~restart
        g_old = g_new
        store(k, X, force_new, strain_new)

    return _simulation(time_s, record, phases, stretch_p * fiber.length_m, strain_p)


def _simulation(time_s, record, phases, preload_length_m, preload_strain) -> TwitchSimulation:
    return TwitchSimulation(
        time_s=time_s,
        length_m=record["length"],
        force_n=record["force"],
        phase=phases,
        strain=record["strain"],
        ec=record["ec"],
        kc_pa=record["kc"],
        tau_c_pa=record["tau"],
        w=record["w"],
        preload_length_m=preload_length_m,
        preload_strain=preload_strain,
    )


def _simulate_compiled(
    arguments, stepper: _Stepper, X0, preload, stretch_p, strain_p, time_s, dt
) -> TwitchSimulation:
    """The time loop of :func:`_simulate` in
    :func:`~cardiocal.reduced.fiber1d_compiled.compiled_protocol`."""
    B, T = X0.shape[0], time_s.size
    values = np.empty((B, 7, T))
    phases = np.empty((B, T), dtype=np.int8)
    parameters, n0_x, n0_v, m0_x, m0_v = arguments
    failed = compiled_protocol(
        np.ascontiguousarray(X0), preload, strain_p, dt, T - 1, parameters, n0_x, n0_v, m0_x, m0_v,
        stepper.h, stepper.area, float(stepper.mass[-1]), stepper.scale, _NEWTON_TOL,
        _EVENT_ITERATIONS, values, phases,
    )  # fmt: skip
    if np.any(failed >= 0):
        worst = int(np.flatnonzero(failed >= 0)[0])
        raise ConvergenceError(
            "fiber twitch: Newton did not converge at t = "
            f"{float(time_s[failed[worst]]):.6g} s (batch member {worst})"
        )
    record = {
        name: np.ascontiguousarray(values[:, k])
        for k, name in enumerate(("length", "force", "strain", "ec", "kc", "tau", "w"))
    }
    return _simulation(time_s, record, phases, stretch_p * stepper.fiber.length_m, strain_p)
