"""The muscle law of Caruel et al. 2013 (section 1), as small composable objects.

* :class:`CrossBridge` -- the moment equations (3a-b) for the stiffness kc and stress tau_c,
* :class:`Relaxation` -- the load-dependent relaxation variable w, eq. (2),
* :class:`TwitchActivation` -- the chemical input u(t), split into |u|+ and w |u|-,
* :class:`SeriesElement` -- the Hill-Maxwell series element, eq. (4),
* :class:`ExponentialPassive` -- W_e = C0 exp(C1 (J1-3)^2) + C2 exp(C3 (J4-1)^2) with the viscous
  pseudo-potential W_v = (eta/2) tr(de/dt)^2, eq. (6),
* :class:`MuscleLaw` -- the composition the reduced models (1D fiber, 0D sphere) use.

Every parameter may be a float or an array with a leading batch axis (one value per simulated
twitch), so a single solver call evaluates many parameter sets. The solvers only call the methods
below and never branch on a component's type: a model extension is a subclass or a new object with
the same methods, e.g. a preload-dependent relaxation or a length-dependent activation is an
activation whose ``rates(time, context, ec)`` reads ``context.preload_strain`` or ``ec`` (returning
d|u|+-/dec for the Newton Jacobian), a nonlinear series element is an object with
``stress(e, ec) -> (S, dS/de, dS/dec)`` and ``energy``; a transducer lag acts on the simulated
force trace, outside the solver.

All quantities are SI (Pa, s, strains dimensionless).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from cardiocal.muscle.curves import PiecewiseLinear


def column(value: Any) -> Any:
    """A per-batch parameter of shape ``(B,)`` as ``(B, 1)`` so it broadcasts over elements."""
    array = np.asarray(value, dtype=float)
    return array[:, None] if array.ndim == 1 else array


@dataclass(frozen=True)
class TwitchContext:
    """What a twitch's protocol tells the muscle law, one entry per batch member.

    ``preload_strain`` is the Green-Lagrange strain of the passive equilibrium under the preload
    (phase (a) of Fig 2); extensions such as a preload-dependent relaxation read it.
    """

    preload_n: np.ndarray
    afterload_n: np.ndarray
    preload_strain: np.ndarray


class Activation(Protocol):
    def rates(
        self, time_s: np.ndarray, context: TwitchContext, ec: np.ndarray
    ) -> tuple[np.ndarray | float, ...]:
        """``(|u|+, |u|-, d|u|+/dec, d|u|-/dec)``, each broadcastable to ``ec`` of shape (B, M)."""


def _logistic(x: np.ndarray) -> np.ndarray:
    return 0.5 * (1.0 + np.tanh(0.5 * x))


@dataclass(frozen=True)
class TwitchActivation:
    """u(t) of one twitch after a stimulus at t = 0 (Sainte-Marie et al. 2006; Caruel 2013 eq. 3).

    u(t) = k_atp [s(t - t_on) - s(t - t_on - d)] - k_rs s(t - t_on - d), with the logistic step
    s(x) = 1 / (1 + exp(-x / ramp)): contraction at rate k_atp from the onset t_on for a duration d,
    then relaxation at rate k_rs. |u|+ drives binding, |u|- unbinding (scaled by w in eq. 3).
    The ramp keeps the twitch a smooth function of t_on and d (the calibration differentiates it).
    """

    k_atp_per_s: Any
    k_rs_per_s: Any
    onset_s: Any
    duration_s: Any
    ramp_s: float = 0.002

    def u(self, time_s: np.ndarray) -> np.ndarray:
        t = column(time_s)
        on = _logistic((t - column(self.onset_s)) / self.ramp_s)
        off = _logistic((t - column(self.onset_s) - column(self.duration_s)) / self.ramp_s)
        return column(self.k_atp_per_s) * (on - off) - column(self.k_rs_per_s) * off

    def rates(
        self, time_s: np.ndarray, context: TwitchContext, ec: np.ndarray
    ) -> tuple[np.ndarray | float, ...]:
        u = self.u(time_s)
        return np.maximum(u, 0.0), np.maximum(-u, 0.0), 0.0, 0.0


@dataclass(frozen=True)
class CrossBridge:
    """Moment equations of the Huxley-type cross-bridge model, Caruel 2013 eq. (3a-b):

    dkc/dt = -(|u|+ + w |u|-) kc + n0(ec) k0 |u|+,
    dtau_c/dt = -(|u|+ + w |u|-) tau_c + n0(ec) sigma0 |u|+ + kc dec/dt,

    with n0(ec) the Frank-Starling fraction of recruitable heads (a curve from config).
    """

    k0_pa: Any
    sigma0_pa: Any
    n0: PiecewiseLinear

    def rates(self, kc, tau_c, ec, ec_dot, u_plus, u_minus, w, du_plus=0.0, du_minus=0.0):
        """Right-hand sides of (3a) and (3b) and their partial derivatives.

        Returns ``(dkc_dt, dtau_dt, partials)``; ``partials[(f, x)]`` is d(rate of f)/dx for
        f in {kc, tau} and x in {kc, tau, w, ec, ec_dot}; ``du_plus``, ``du_minus`` are the
        derivatives of |u|+ and |u|- with respect to ec (zero unless the activation depends on ec).
        """
        n0, dn0 = self.n0(ec)
        k0, sigma0 = column(self.k0_pa), column(self.sigma0_pa)
        decay = u_plus + w * u_minus
        ddecay_dec = du_plus + w * du_minus
        partials = {
            ("kc", "kc"): -decay,
            ("kc", "w"): -u_minus * kc,
            ("kc", "ec"): -ddecay_dec * kc + k0 * (dn0 * u_plus + n0 * du_plus),
            ("tau", "tau"): -decay,
            ("tau", "w"): -u_minus * tau_c,
            ("tau", "kc"): ec_dot,
            ("tau", "ec"): -ddecay_dec * tau_c + sigma0 * (dn0 * u_plus + n0 * du_plus),
            ("tau", "ec_dot"): kc,
        }
        return (
            -decay * kc + n0 * k0 * u_plus,
            -decay * tau_c + n0 * sigma0 * u_plus + kc * ec_dot,
            partials,
        )


@dataclass(frozen=True)
class Relaxation:
    """Load-dependent relaxation, Caruel 2013 eq. (2): alpha_r dw/dt = m0(ec) - w; the unbinding
    rate is w |u|- (eq. 3), so a shortened sarcomere (small ec, large m0) relaxes faster."""

    alpha_r_s: Any
    m0: PiecewiseLinear

    def rate(self, w, ec):
        """dw/dt = (m0(ec) - w)/alpha_r and its derivatives with respect to w and ec."""
        m0, dm0 = self.m0(ec)
        alpha = column(self.alpha_r_s)
        return (m0 - w) / alpha, -1.0 / alpha + 0.0 * w, dm0 / alpha


@dataclass(frozen=True)
class SeriesElement:
    """Hill-Maxwell series element, Caruel 2013 eq. (4):

    tau_c + mu dec/dt = S(e, ec) = Es (e - ec)(1 + 2e) / (1 + 2ec)^3.

    S = -dW_s/dec for the series energy W_s = (Es/2) e_s^2 with e_s = (e - ec)/(1 + 2ec); the
    fibre stress is sigma_1D = dW_s/de = S (1 + 2ec)/(1 + 2e) = Es (e - ec)/(1 + 2ec)^2
    (eqs. 6, 15).
    """

    Es_pa: Any
    mu_pa_s: Any

    def energy(self, e, ec):
        es = (e - ec) / (1.0 + 2.0 * ec)
        return 0.5 * column(self.Es_pa) * es**2

    def stress(self, e, ec):
        """S(e, ec) and its partial derivatives dS/de, dS/dec."""
        Es = column(self.Es_pa)
        a = 1.0 + 2.0 * e
        b = 1.0 + 2.0 * ec
        S = Es * (e - ec) * a / b**3
        dS_de = Es * (a + 2.0 * (e - ec)) / b**3
        dS_dec = Es * (-a / b**3 - 6.0 * (e - ec) * a / b**4)
        return S, dS_de, dS_dec


@dataclass(frozen=True)
class ExponentialPassive:
    """W_e = C0 exp(C1 (J1 - 3)^2) + C2 exp(C3 (J4 - 1)^2) (Caruel 2013, calibration paragraph,
    after Holzapfel & Ogden 2009) and W_v = (eta/2) tr(de/dt)^2 (section 1)."""

    C0_pa: Any
    C1: Any
    C2_pa: Any
    C3: Any
    eta_pa_s: Any

    def energy(self, J1, J2, J4):
        return column(self.C0_pa) * np.exp(column(self.C1) * (J1 - 3.0) ** 2) + column(
            self.C2_pa
        ) * np.exp(column(self.C3) * (J4 - 1.0) ** 2)

    def derivatives(self, J1, J2, J4):
        """(W1, W2, W4) = dW/dJi and the diagonal second derivatives (W11, W22, W44)."""
        C0, C1, C2, C3 = (column(p) for p in (self.C0_pa, self.C1, self.C2_pa, self.C3))
        x1, x4 = J1 - 3.0, J4 - 1.0
        g1, g4 = C0 * np.exp(C1 * x1**2), C2 * np.exp(C3 * x4**2)
        W1, W4 = 2.0 * C1 * x1 * g1, 2.0 * C3 * x4 * g4
        W11 = 2.0 * C1 * g1 * (1.0 + 2.0 * C1 * x1**2)
        W44 = 2.0 * C3 * g4 * (1.0 + 2.0 * C3 * x4**2)
        zero = np.zeros_like(W1)
        return (W1, zero, W4), (W11, zero, W44)


@dataclass(frozen=True)
class NeoHookeanPassive:
    """W_e = (mu/2)(J1 - 3) with W_v = (eta/2) tr(de/dt)^2: the reference law of the thick-sphere
    verification of the 0D model (same interface as :class:`ExponentialPassive`)."""

    mu_pa: Any
    eta_pa_s: Any = 0.0

    def energy(self, J1, J2, J4):
        return 0.5 * column(self.mu_pa) * (J1 - 3.0)

    def derivatives(self, J1, J2, J4):
        zero = np.zeros_like(J1)
        return (0.5 * column(self.mu_pa) + zero, zero, zero), (zero, zero, zero)


@dataclass(frozen=True)
class ReducedKinematics:
    """Incompressible kinematics reduced to one stretch measure C (Caruel 2013 sections 2.1-2.2).

    ``uniaxial`` (1D fibre): C = diag(C, C^-1/2, C^-1/2), J1 = C + 2C^-1/2,
    J2 = 2C^1/2 + C^-1, J4 = C.
    ``spherical`` (0D sphere): C = diag(C^-2, C, C), J1 = 2C + C^-2, J2 = C^2 + 2C^-1, J4 = C.
    With the radial stress eliminated (eqs. 11, 14) the passive stress conjugate to C/2 is
    2 dW_e/dC of the reduced energy; it equals the paper's closed forms
    2(1 - C^-3/2)(W1 + C^-1/2 W2) + 2 W4 (1D, after eq. 15) and 4(1 - C^-3)(W1 + C W2) + 2 W4 (0D).
    tr(de/dt)^2 = q(C) (dC/dt)^2 / 4 with q = 1 + C^-3/2 (1D) and q = 2 (1 + 2 C^-6) (0D), so the
    viscous stress is eta q(C) dC/dt / 2 (the paper's (eta/2) Cdot (1 + C^-3/2) and
    eta Cdot (1 + 2 C^-6)).
    """

    kind: str

    def invariants(self, C):
        """(J1, J2, J4), their first and their second derivatives with respect to C."""
        if self.kind == "uniaxial":
            r = 1.0 / np.sqrt(C)  # C^-1/2
            ic = 1.0 / C
            J = (C + 2.0 * r, 2.0 / r + ic, C)
            dJ = (1.0 - ic * r, r - ic * ic, np.ones_like(C))
            d2J = (1.5 * ic * ic * r, -0.5 * ic * r + 2.0 * ic**3, np.zeros_like(C))
        elif self.kind == "spherical":
            ic = 1.0 / C
            J = (2.0 * C + ic * ic, C * C + 2.0 * ic, C)
            dJ = (2.0 - 2.0 * ic**3, 2.0 * C - 2.0 * ic * ic, np.ones_like(C))
            d2J = (6.0 * ic**4, 2.0 + 4.0 * ic**3, np.zeros_like(C))
        else:
            raise ValueError(f"unknown reduced kinematics {self.kind!r}")
        return J, dJ, d2J

    def viscous_factor(self, C):
        """q(C) and dq/dC."""
        if self.kind == "uniaxial":
            return 1.0 + 0.5 * C**-3.0, -1.5 * C**-4.0
        return 2.0 + 4.0 * C**-6.0, -24.0 * C**-7.0


UNIAXIAL = ReducedKinematics("uniaxial")
SPHERICAL = ReducedKinematics("spherical")


@dataclass(frozen=True)
class MuscleLaw:
    """The full constitutive law at one material point (Caruel 2013 eqs. 2-6)."""

    passive: ExponentialPassive
    series: SeriesElement
    crossbridge: CrossBridge
    relaxation: Relaxation
    activation: Activation = field(compare=False)

    def passive_stress(self, kinematics: ReducedKinematics, C):
        """Hyperelastic stress 2 dW_e/dC of the reduced energy and its derivative with
        respect to C."""
        J, dJ, d2J = kinematics.invariants(C)
        W, W2nd = self.passive.derivatives(*J)
        stress = 2.0 * sum(Wi * dJi for Wi, dJi in zip(W, dJ, strict=True))
        slope = 2.0 * sum(
            Wii * dJi**2 + Wi * d2Ji for Wi, Wii, dJi, d2Ji in zip(W, W2nd, dJ, d2J, strict=True)
        )
        return stress, slope

    def passive_energy(self, kinematics: ReducedKinematics, C):
        J, _, _ = kinematics.invariants(C)
        return self.passive.energy(*J)

    def viscous_stress(self, kinematics: ReducedKinematics, C, C_dot):
        """eta q(C) dC/dt / 2 and its derivatives with respect to C and dC/dt."""
        q, dq = kinematics.viscous_factor(C)
        eta = column(self.passive.eta_pa_s)
        return 0.5 * eta * q * C_dot, 0.5 * eta * dq * C_dot, 0.5 * eta * q
