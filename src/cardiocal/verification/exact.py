r"""Rivlin's exact solution: combined extension and torsion of an incompressible
neo-Hookean cylinder.

Rivlin (1949, Phil. Trans. R. Soc. A 242, 173-195; Ogden, *Non-linear Elastic Deformations*,
1984, section 5.3.3). A solid cylinder (radius A) or a tube (radii A_i < A_o), length L, axis z,
``W = mu/2 (I1 - 3)``, Cauchy stress ``sigma = mu B - p I``. Reference point (R, Theta, Z) goes to

    r = sqrt(a_i^2 + (R^2 - A_i^2) / lambda),   theta = Theta + psi Z,   z = lambda Z

with stretch ``lambda`` and twist ``psi`` per unit *reference* length (``a_i = A_i = 0`` for the
solid cylinder). The map is isochoric: ``r dr lambda = R dR``. In the cylindrical bases

    F = [[R/(lambda r), 0, 0], [0, r/R, r psi], [0, 0, lambda]]
    B_rr = R^2/(lambda^2 r^2),  B_tt = r^2/R^2 + r^2 psi^2,  B_zz = lambda^2,  B_tz = lambda r psi.

Radial equilibrium ``d sigma_rr/dr + (sigma_rr - sigma_tt)/r = 0`` with
``sigma_rr - sigma_tt = mu (B_rr - B_tt)`` integrates from the free inner surface
(``sigma_rr(a_i) = 0``) to

    sigma_rr(r) = -mu int_{a_i}^{r} (B_rr - B_tt) / r' dr'

and the free outer surface ``sigma_rr(a_o) = 0`` fixes ``a_i`` (a scalar root; for the solid
cylinder ``a_i = 0`` and ``r = R / sqrt(lambda)``). Then ``p = mu B_rr - sigma_rr``,
``sigma_zz = mu lambda^2 - p``, ``sigma_tz = mu lambda r psi``, and on an end face

    N = int 2 pi r sigma_zz dr,      M = int 2 pi r^2 sigma_tz dr.

For the solid cylinder (``tau = psi / lambda``, twist per deformed length) these are closed form:
``sigma_rr = mu tau^2 lambda^2 (r^2 - a^2)/2`` with ``a^2 = A^2/lambda``, and

    N = pi mu A^2 (lambda - lambda^-2) - pi mu psi^2 A^4 / (4 lambda^2),
    M = pi mu psi A^4 / (2 lambda).

The lateral surfaces are traction free and the end faces carry the displacement above, so the
same field is the exact solution of the boundary-value problem with that displacement prescribed
on both ends. Units: kPa, mm, forces in mN (kPa mm^2), torques in mN mm.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import overload

import numpy as np
from scipy import integrate, optimize

from cardiocal.errors import InputError


@dataclass(frozen=True)
class RivlinExtensionTorsion:
    """Exact extension-torsion field of a neo-Hookean solid cylinder
    (``inner_radius_mm = 0``) or tube."""

    mu_kpa: float
    outer_radius_mm: float
    length_mm: float
    stretch: float
    twist_rad_per_mm: float  # per unit reference length
    inner_radius_mm: float = 0.0

    def __post_init__(self) -> None:
        if not (
            0 <= self.inner_radius_mm < self.outer_radius_mm
            and self.mu_kpa > 0
            and self.stretch > 0
            and self.length_mm > 0
        ):
            raise InputError(
                None,
                "RivlinExtensionTorsion",
                "needs 0 <= inner < outer radius and positive mu, stretch, length",
            )

    @overload
    def radius(self, R: float, a_i: float | None = None) -> float: ...
    @overload
    def radius(self, R: np.ndarray, a_i: float | None = None) -> np.ndarray: ...
    def radius(self, R: float | np.ndarray, a_i: float | None = None) -> float | np.ndarray:
        """Deformed radius ``r(R)`` (mm)."""
        a_i = self.deformed_inner_radius_mm if a_i is None else a_i
        return np.sqrt(a_i**2 + (np.asarray(R) ** 2 - self.inner_radius_mm**2) / self.stretch)

    def _b_difference(self, R: np.ndarray, a_i: float) -> np.ndarray:
        """``(B_rr - B_tt) / r * dr/dR`` as a function of R (integrand of sigma_rr)."""
        lam, psi = self.stretch, self.twist_rad_per_mm
        r = self.radius(R, a_i)
        b_rr = R**2 / (lam**2 * r**2)
        b_tt = r**2 / R**2 + r**2 * psi**2
        return (b_rr - b_tt) / r * (R / (lam * r))

    @cached_property
    def deformed_inner_radius_mm(self) -> float:
        """``a_i`` from ``sigma_rr(a_o) = 0`` (0 for the solid cylinder)."""
        if self.inner_radius_mm == 0.0:
            return 0.0

        def outer_stress(a_i: float) -> float:
            return integrate.quad(
                self._b_difference,
                self.inner_radius_mm,
                self.outer_radius_mm,
                args=(a_i,),
                epsabs=1e-14,
                epsrel=1e-13,
                limit=200,
            )[0]

        guess = self.inner_radius_mm / np.sqrt(self.stretch)
        return float(
            optimize.brentq(outer_stress, 0.2 * guess, 3.0 * guess, xtol=1e-14, rtol=1e-15)
        )

    def radial_stress_kpa(self, R: float) -> float:
        """``sigma_rr`` at reference radius R."""
        a_i = self.deformed_inner_radius_mm
        if self.inner_radius_mm == 0.0:
            lam, psi = self.stretch, self.twist_rad_per_mm
            tau = psi / lam
            return (
                0.5
                * self.mu_kpa
                * tau**2
                * lam**2
                * (self.radius(R) ** 2 - self.outer_radius_mm**2 / lam)
            )
        return (
            -self.mu_kpa
            * integrate.quad(
                self._b_difference,
                self.inner_radius_mm,
                R,
                args=(a_i,),
                epsabs=1e-14,
                epsrel=1e-13,
                limit=200,
            )[0]
        )

    def _end_face_integrals(self) -> tuple[float, float]:
        lam, psi, mu = self.stretch, self.twist_rad_per_mm, self.mu_kpa

        def sigma_zz(R: float) -> float:
            r = float(self.radius(R))
            b_rr = (R / (lam * r)) ** 2 if R > 0 else 1.0 / lam
            return mu * lam**2 - (mu * b_rr - self.radial_stress_kpa(R))

        # dr = R dR / (lambda r): 2 pi r dr = 2 pi R dR / lambda
        force = integrate.quad(
            lambda R: 2 * np.pi * R / lam * sigma_zz(R),
            self.inner_radius_mm,
            self.outer_radius_mm,
            epsabs=0,
            epsrel=1e-13,
            limit=200,
        )[0]
        torque = integrate.quad(
            lambda R: (
                2 * np.pi * R / lam * float(self.radius(R)) * mu * lam * float(self.radius(R)) * psi
            ),
            self.inner_radius_mm,
            self.outer_radius_mm,
            epsabs=0,
            epsrel=1e-13,
            limit=200,
        )[0]
        return force, torque

    @cached_property
    def axial_force_mn(self) -> float:
        """Axial force on the end face z = lambda L (mN), positive in tension."""
        if self.inner_radius_mm == 0.0:
            lam, psi, mu, A = self.stretch, self.twist_rad_per_mm, self.mu_kpa, self.outer_radius_mm
            return np.pi * mu * A**2 * (lam - lam**-2) - np.pi * mu * psi**2 * A**4 / (4 * lam**2)
        return self._end_face_integrals()[0]

    @cached_property
    def torque_mn_mm(self) -> float:
        """Torque about the axis on the end face z = lambda L (mN mm), positive with the twist."""
        if self.inner_radius_mm == 0.0:
            return (
                np.pi
                * self.mu_kpa
                * self.twist_rad_per_mm
                * self.outer_radius_mm**4
                / (2 * self.stretch)
            )
        return self._end_face_integrals()[1]

    def displacement(self, X: np.ndarray, load: float = 1.0) -> np.ndarray:
        """Exact displacement (3, n) at reference points X (3, n) for the load fraction ``load``.

        ``load`` scales the stretch increment and the twist linearly
        (``lambda = 1 + load (lambda_1 - 1)``, ``psi = load psi_1``), the loading path of the
        verification; each intermediate state is itself an exact Rivlin state.
        """
        state = self.at_load(load)
        R = np.hypot(X[0], X[1])
        Theta = np.arctan2(X[1], X[0])
        r = state.radius(R)
        theta = Theta + state.twist_rad_per_mm * X[2]
        return np.array([r * np.cos(theta), r * np.sin(theta), state.stretch * X[2]]) - X

    def at_load(self, load: float) -> RivlinExtensionTorsion:
        """The exact state at load fraction ``load`` of this one."""
        if load == 1.0:
            return self
        return RivlinExtensionTorsion(
            self.mu_kpa,
            self.outer_radius_mm,
            self.length_mm,
            1.0 + load * (self.stretch - 1.0),
            load * self.twist_rad_per_mm,
            self.inner_radius_mm,
        )
