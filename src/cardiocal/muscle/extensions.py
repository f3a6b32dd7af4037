"""Nested extensions of the muscle law and of the measurement (the fibre family's candidates).

Each extension is a new object with the methods of the component it replaces (the solver never
branches on a type), with one parameter whose zero value gives back the baseline of
:mod:`cardiocal.muscle.laws` exactly. The activation extensions subclass
:class:`~cardiocal.muscle.laws.TwitchActivation`, so dotted parameter names
(``activation.duration_s``) keep working on the extended law. Parameters may be per-batch arrays.

* :class:`PreloadDependentRelaxation` -- relaxation comes later at a lower preload: the paper's
  suspect (Caruel 2013, section 4 and Fig 3(d): "at low preload the model relaxes earlier than the
  muscle").
* :class:`LengthDependentActivation` -- the binding rate depends on the sarcomere strain ec.
* :class:`NonlinearSeriesElement` -- a strain-stiffening series element (Es grows with e_s).
* :class:`TransducerLag` -- first-order dynamics of the force transducer.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.signal import lfilter, lfilter_zi

from cardiocal.muscle.laws import SeriesElement, TwitchActivation, TwitchContext, column


@dataclass(frozen=True)
class PreloadDependentRelaxation(TwitchActivation):
    """The active state ends later when the preload stretch is smaller:

        d(e_p) = d + delay_s_per_strain (e_ref - e_p),

    with e_p the Green-Lagrange strain of the passive equilibrium under the twitch's preload and
    e_ref a reference strain (with d refitted, e_ref only re-labels d). Relaxation of a twitch at a
    low preload then starts ``delay_s_per_strain (e_ref - e_p)`` seconds later than the baseline
    law (Caruel 2013, section 4: the relaxation at low preload comes later than the model's).
    """

    delay_s_per_strain: Any = 0.0
    reference_strain: float = 0.4

    def rates(
        self, time_s: np.ndarray, context: TwitchContext, ec: np.ndarray
    ) -> tuple[np.ndarray | float, ...]:
        shift = np.asarray(self.delay_s_per_strain, dtype=float) * (
            self.reference_strain - np.asarray(context.preload_strain, dtype=float)
        )
        base = TwitchActivation(
            self.k_atp_per_s,
            self.k_rs_per_s,
            self.onset_s,
            np.asarray(self.duration_s, dtype=float) + shift,
            self.ramp_s,
        )
        return base.rates(time_s, context, ec)


@dataclass(frozen=True)
class LengthDependentActivation(TwitchActivation):
    """Binding kinetics that depend on the sarcomere strain (length-dependent activation):

        |u|+ -> |u|+ exp(sensitivity (ec - e_ref)),

    so that a sarcomere longer than the reference strain binds faster (sensitivity > 0) and a
    shortening sarcomere slows its own activation. The derivative d|u|+/dec = sensitivity |u|+
    enters the cross-bridge Jacobian through :meth:`CrossBridge.rates` (Caruel 2013 eq. 3a-b).
    """

    sensitivity: Any = 0.0
    reference_strain: float = 0.4

    def rates(
        self, time_s: np.ndarray, context: TwitchContext, ec: np.ndarray
    ) -> tuple[np.ndarray | float, ...]:
        u_plus, u_minus, _, _ = super().rates(time_s, context, ec)
        slope = column(self.sensitivity)
        factor = np.exp(slope * (ec - self.reference_strain))
        return u_plus * factor, u_minus, slope * u_plus * factor, 0.0


@dataclass(frozen=True)
class NonlinearSeriesElement(SeriesElement):
    """Strain-stiffening series element: W_s = Es (e_s^2 / 2 + stiffening e_s^3 / 3),
    e_s = (e - ec)/(1 + 2ec),

    i.e. a tangent modulus Es (1 + 2 stiffening e_s) instead of the constant Es of Caruel 2013
    eq. (4). With dW_s/de_s = Es e_s (1 + stiffening e_s) the stress of eq. (4) becomes
    S = Es (e - ec)(1 + 2e)/(1 + 2ec)^3 (1 + stiffening e_s) (derivation as in
    :class:`SeriesElement`).
    """

    stiffening: Any = 0.0

    def energy(self, e, ec):
        es = (e - ec) / (1.0 + 2.0 * ec)
        return column(self.Es_pa) * (0.5 * es**2 + column(self.stiffening) * es**3 / 3.0)

    def stress(self, e, ec):
        S, S_e, S_ec = super().stress(e, ec)
        gamma = column(self.stiffening)
        b = 1.0 + 2.0 * ec
        es = (e - ec) / b
        factor = 1.0 + gamma * es
        des_de = 1.0 / b
        des_dec = -(1.0 + 2.0 * e) / b**2
        return S * factor, S_e * factor + S * gamma * des_de, S_ec * factor + S * gamma * des_dec


@dataclass(frozen=True)
class TransducerLag:
    """First-order force transducer: lag_s dF_rec/dt + F_rec = F, started at rest (F_rec(0) = F(0)).

    On a uniform grid with F linear between samples (first-order hold) the exact update is
    F_rec[k+1] = a F_rec[k] + (1 - a) F[k] + (F[k+1] - F[k]) (1 - lag (1 - a)/h),  a = exp(-h/lag),
    a linear recursive filter (``scipy.signal.lfilter``). ``lag_s = 0`` is the ideal transducer.
    """

    lag_s: Any = 0.0

    def record(self, time_s: np.ndarray, force: np.ndarray) -> np.ndarray:
        """Recorded force of every row of ``force`` (shape (B, T)) on the uniform ``time_s``."""
        force = np.atleast_2d(np.asarray(force, dtype=float))
        lag = np.broadcast_to(np.asarray(self.lag_s, dtype=float), (force.shape[0],))
        if np.any(lag < 0):
            raise ValueError(f"transducer lag must be >= 0 s, got {lag.min()}")
        h = float(time_s[1] - time_s[0])
        out = force.copy()
        for row in np.flatnonzero(lag > 0):
            a = np.exp(-h / lag[row])
            memory = lag[row] * (1.0 - a) / h
            b_coef, a_coef = [1.0 - memory, memory - a], [1.0, -a]
            out[row], _ = lfilter(
                b_coef, a_coef, force[row], zi=lfilter_zi(b_coef, a_coef) * force[row, 0]
            )
        return out
