"""Isotropic hyperelastic laws as strain energies ``W(I1, I2)``; stresses in kPa, lengths in mm.

Every material the solver takes has one method, ``stress_and_tangent(F, isochoric, tangent, cells,
load)``: the first Piola-Kirchhoff stress ``P`` and ``A = dP/dF`` at deformation gradients ``F``
of the elements ``cells`` (a slice or index array into the mesh's elements; the law's per-point
data, such as a fibre field, is indexed with it) at load parameter ``load`` (an active tension's
time). The solver never looks at what the law is (:mod:`cardiocal.fe.cardiac_laws` holds the
fibre laws and the active stress).

An isotropic law is a frozen dataclass with ``derivatives(I1, I2) -> EnergyDerivatives`` (the
partial derivatives of ``W`` up to second order) and ``energy(I1, I2)``; :class:`IsotropicLaw` turns
these into the first Piola-Kirchhoff stress and its tangent with the chain rule

    P = W_1 dI1/dF + W_2 dI2/dF
    A = dP/dF = sum_ab W_ab dIa/dF x dIb/dF + sum_a W_a d2Ia/dF dF

(:func:`stress_and_tangent`), so a new law needs only its energy derivatives and never touches
the solver. In the exactly incompressible formulation (Zhu et al. 2014, section 4) the invariants
are those of ``C``; in the nearly incompressible formulation they are the isochoric invariants
``J^(-2/3) I1``, ``J^(-4/3) I2`` (:mod:`cardiocal.fe.kinematics`). The hydrostatic part is the
pressure field of the mixed formulation, not part of the law.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, TypeAlias

import numpy as np

from cardiocal.errors import InputError
from cardiocal.fe.kinematics import invariants, outer

Scalar: TypeAlias = float | np.ndarray


@dataclass(frozen=True)
class EnergyDerivatives:
    """Partial derivatives of ``W(I1, I2)``; an exact ``0.0`` marks a term the law does not have."""

    w1: Scalar
    w2: Scalar = 0.0
    w11: Scalar = 0.0
    w12: Scalar = 0.0
    w22: Scalar = 0.0


class Material(Protocol):
    """What the solver needs from a material law."""

    def stress_and_tangent(
        self,
        F: np.ndarray,
        isochoric: bool,
        tangent: bool = True,
        cells: slice | np.ndarray | None = None,
        load: float = 0.0,
    ) -> tuple[np.ndarray, np.ndarray | None]: ...


class IsotropicMaterial(Protocol):
    """An isotropic law ``W(I1, I2)``: energy and its partial derivatives."""

    def energy(self, I1: np.ndarray, I2: np.ndarray) -> np.ndarray: ...

    def derivatives(self, I1: np.ndarray, I2: np.ndarray) -> EnergyDerivatives: ...

    @property
    def uses_i2(self) -> bool: ...


def _positive(owner: str, **values: float) -> None:
    for name, value in values.items():
        if not (np.isfinite(value) and value > 0):
            raise InputError(None, f"{owner}.{name}", f"must be a positive number, got {value}")


class IsotropicLaw:
    """Base of the isotropic laws: the stress and tangent from ``derivatives`` by the chain rule.

    Isotropic laws carry no per-point data and no load dependence, so ``cells`` and
    ``load`` are unused.
    """

    def stress_and_tangent(
        self,
        F: np.ndarray,
        isochoric: bool,
        tangent: bool = True,
        cells: slice | np.ndarray | None = None,
        load: float = 0.0,
    ) -> tuple[np.ndarray, np.ndarray | None]:
        return _chain_rule(self, F, isochoric, tangent)  # type: ignore[arg-type]  # subclasses are IsotropicMaterial


@dataclass(frozen=True)
class NeoHookean(IsotropicLaw):
    """``W = mu/2 (I1 - 3)``, the phantom material law (Zhu et al. 2014, section 4)."""

    mu_kpa: float

    def __post_init__(self) -> None:
        _positive("NeoHookean", mu_kpa=self.mu_kpa)

    uses_i2 = False

    def energy(self, I1: np.ndarray, I2: np.ndarray) -> np.ndarray:
        return 0.5 * self.mu_kpa * (I1 - 3.0)

    def derivatives(self, I1: np.ndarray, I2: np.ndarray) -> EnergyDerivatives:
        return EnergyDerivatives(w1=0.5 * self.mu_kpa)


@dataclass(frozen=True)
class MooneyRivlin(IsotropicLaw):
    """``W = c1 (I1 - 3) + c2 (I2 - 3)`` (Mooney 1940; Rivlin 1948); shear modulus
    ``2 (c1 + c2)``."""

    c1_kpa: float
    c2_kpa: float

    def __post_init__(self) -> None:
        _positive("MooneyRivlin", c1_kpa=self.c1_kpa, c2_kpa=self.c2_kpa)

    uses_i2 = True

    def energy(self, I1: np.ndarray, I2: np.ndarray) -> np.ndarray:
        return self.c1_kpa * (I1 - 3.0) + self.c2_kpa * (I2 - 3.0)

    def derivatives(self, I1: np.ndarray, I2: np.ndarray) -> EnergyDerivatives:
        return EnergyDerivatives(w1=self.c1_kpa, w2=self.c2_kpa)


@dataclass(frozen=True)
class Yeoh(IsotropicLaw):
    """``W = c1 (I1 - 3) + c2 (I1 - 3)^2 + c3 (I1 - 3)^3`` (Yeoh 1993); strain-stiffening
    for c2, c3 > 0."""

    c1_kpa: float
    c2_kpa: float
    c3_kpa: float

    def __post_init__(self) -> None:
        _positive("Yeoh", c1_kpa=self.c1_kpa)

    uses_i2 = False

    def energy(self, I1: np.ndarray, I2: np.ndarray) -> np.ndarray:
        x = I1 - 3.0
        return self.c1_kpa * x + self.c2_kpa * x**2 + self.c3_kpa * x**3

    def derivatives(self, I1: np.ndarray, I2: np.ndarray) -> EnergyDerivatives:
        x = I1 - 3.0
        return EnergyDerivatives(
            w1=self.c1_kpa + 2.0 * self.c2_kpa * x + 3.0 * self.c3_kpa * x**2,
            w11=2.0 * self.c2_kpa + 6.0 * self.c3_kpa * x,
        )


@dataclass(frozen=True)
class Gent(IsotropicLaw):
    """``W = -mu Jm / 2 ln(1 - (I1 - 3)/Jm)`` (Gent 1996); stiffens without bound as
    ``I1 - 3 -> Jm``."""

    mu_kpa: float
    jm: float

    def __post_init__(self) -> None:
        _positive("Gent", mu_kpa=self.mu_kpa, jm=self.jm)

    uses_i2 = False

    def energy(self, I1: np.ndarray, I2: np.ndarray) -> np.ndarray:
        return -0.5 * self.mu_kpa * self.jm * np.log(1.0 - (I1 - 3.0) / self.jm)

    def derivatives(self, I1: np.ndarray, I2: np.ndarray) -> EnergyDerivatives:
        # beyond the locking stretch the energy is undefined: NaN makes the Newton step
        # fail and cut back
        with np.errstate(divide="ignore", invalid="ignore"):
            gap = np.where(I1 - 3.0 < self.jm, self.jm - (I1 - 3.0), np.nan)
            return EnergyDerivatives(
                w1=0.5 * self.mu_kpa * self.jm / gap, w11=0.5 * self.mu_kpa * self.jm / gap**2
            )


def _has(term: Scalar) -> bool:
    return not (np.isscalar(term) and term == 0.0)


def stress_and_tangent(
    material: Material,
    F: np.ndarray,
    isochoric: bool,
    tangent: bool = True,
    cells: slice | np.ndarray | None = None,
    load: float = 0.0,
) -> tuple[np.ndarray, np.ndarray | None]:
    """First Piola-Kirchhoff stress ``P = dW/dF`` (kPa) and ``A = dP/dF`` of the law alone.

    ``F`` is ``(..., 3, 3)``; ``P`` is ``(..., 3, 3)`` and ``A`` ``(..., 3, 3, 3, 3)`` (or ``None``
    if ``tangent`` is false). ``cells`` and ``load`` as in the module docstring.
    """
    return material.stress_and_tangent(F, isochoric, tangent, cells, load)


def _chain_rule(
    material: IsotropicMaterial, F: np.ndarray, isochoric: bool, tangent: bool
) -> tuple[np.ndarray, np.ndarray | None]:
    """``P`` and ``A`` of an isotropic law ``W(I1, I2)`` (equations in the module docstring)."""
    i1, i2 = invariants(F, isochoric=isochoric, need_i2=material.uses_i2, tangent=tangent)
    I2 = i2.value if i2 is not None else np.zeros_like(i1.value)
    d = material.derivatives(i1.value, I2)
    e2 = (..., None, None)
    e4 = (..., None, None, None, None)
    P = np.asarray(d.w1)[e2] * i1.first
    if i2 is not None and _has(d.w2):
        P = P + np.asarray(d.w2)[e2] * i2.first
    if not tangent:
        return P, None
    A = np.asarray(d.w1)[e4] * i1.second
    A = np.broadcast_to(A, F.shape + (3, 3)).copy() if A.shape != F.shape + (3, 3) else A
    if _has(d.w11):
        A += np.asarray(d.w11)[e4] * outer(i1.first, i1.first)
    if i2 is not None:
        if _has(d.w2):
            A += np.asarray(d.w2)[e4] * i2.second
        if _has(d.w12):
            A += np.asarray(d.w12)[e4] * (outer(i1.first, i2.first) + outer(i2.first, i1.first))
        if _has(d.w22):
            A += np.asarray(d.w22)[e4] * outer(i2.first, i2.first)
    return P, A
