"""Kinematics of the total-Lagrangian formulation, vectorised over any leading axes.

All functions take the deformation gradient ``F = I + Grad u`` as an array ``(..., 3, 3)`` with
``F[..., i, J]`` (spatial index i, material index J). Fourth-order tensors are ``(..., 3, 3, 3, 3)``
indexed ``[i, J, k, L]`` as the derivative ``d(.)_iJ / dF_kL``.

Invariants of ``C = F^T F`` and their first and second derivatives with respect to ``F``
(Holzapfel, *Nonlinear Solid Mechanics*, 2000, sections 2.5-2.6 and 6.1):

    I1 = tr C = F : F                     dI1/dF = 2 F
    I2 = (I1^2 - C : C) / 2               dI2/dF = 2 (I1 F - F C)
    J  = det F                            dJ/dF  = J H,   H = F^-T

    d2I1/dF_iJ dF_kL = 2 d_ik d_JL
    d2I2/dF_iJ dF_kL = 2 (2 F_iJ F_kL + I1 d_ik d_JL - d_ik C_JL - F_iL F_kJ - B_ik d_JL), B = F F^T
    d2J /dF_iJ dF_kL = J (H_iJ H_kL - H_iL H_kJ)

Isochoric invariants ``Ib1 = J^(-2/3) I1`` and ``Ib2 = J^(-4/3) I2`` (Flory split) follow from
the product rule for ``g = J^a I``:

    dg  = J^a dI + a J^(a-1) I dJ
    d2g = J^a d2I + a J^(a-1) (dI x dJ + dJ x dI) + a (a-1) J^(a-2) I dJ x dJ + a J^(a-1) I d2J
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

EYE = np.eye(3)
#: ``d_ik d_JL`` as an array [i, J, k, L]
IDENTITY4 = np.einsum("ik,JL->iJkL", EYE, EYE)


def outer(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``(a x b)_iJkL = a_iJ b_kL``."""
    return a[..., :, :, None, None] * b[..., None, None, :, :]


def determinant_and_inverse_transpose(F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``J = det F`` and ``H = F^-T`` from the cofactor matrix (no LAPACK call per point)."""
    cof = np.empty_like(F)
    cof[..., 0, 0] = F[..., 1, 1] * F[..., 2, 2] - F[..., 1, 2] * F[..., 2, 1]
    cof[..., 0, 1] = F[..., 1, 2] * F[..., 2, 0] - F[..., 1, 0] * F[..., 2, 2]
    cof[..., 0, 2] = F[..., 1, 0] * F[..., 2, 1] - F[..., 1, 1] * F[..., 2, 0]
    cof[..., 1, 0] = F[..., 0, 2] * F[..., 2, 1] - F[..., 0, 1] * F[..., 2, 2]
    cof[..., 1, 1] = F[..., 0, 0] * F[..., 2, 2] - F[..., 0, 2] * F[..., 2, 0]
    cof[..., 1, 2] = F[..., 0, 1] * F[..., 2, 0] - F[..., 0, 0] * F[..., 2, 1]
    cof[..., 2, 0] = F[..., 0, 1] * F[..., 1, 2] - F[..., 0, 2] * F[..., 1, 1]
    cof[..., 2, 1] = F[..., 0, 2] * F[..., 1, 0] - F[..., 0, 0] * F[..., 1, 2]
    cof[..., 2, 2] = F[..., 0, 0] * F[..., 1, 1] - F[..., 0, 1] * F[..., 1, 0]
    J = np.einsum("...ij,...ij->...", F, cof) / 3.0
    with np.errstate(divide="ignore", invalid="ignore"):
        H = cof / J[..., None, None]
    return J, H


def jacobian_second_derivative(J: np.ndarray, H: np.ndarray) -> np.ndarray:
    """``d2J/dF dF = J (H x H - H_iL H_kJ)``."""
    return J[..., None, None, None, None] * (outer(H, H) - np.einsum("...iL,...kJ->...iJkL", H, H))


@dataclass(frozen=True)
class Invariant:
    """An invariant's value and its first and second derivatives with respect to ``F``.

    ``second`` is ``None`` when the caller asked only for values and first derivatives.
    """

    value: np.ndarray
    first: np.ndarray
    second: np.ndarray | None


def invariants(
    F: np.ndarray, isochoric: bool, need_i2: bool, tangent: bool = True
) -> tuple[Invariant, Invariant | None]:
    """``(I1, I2)`` (or their isochoric versions) with derivatives; I2 only when ``need_i2``."""
    I1 = np.einsum("...iJ,...iJ->...", F, F)
    i1 = Invariant(I1, 2.0 * F, 2.0 * IDENTITY4 if tangent else None)
    i2 = None
    if need_i2:
        C = np.einsum("...kI,...kJ->...IJ", F, F)
        FC = F @ C
        I2 = 0.5 * (I1**2 - np.einsum("...IJ,...IJ->...", C, C))
        second = None
        if tangent:
            B = np.einsum("...iK,...kK->...ik", F, F)
            second = 2.0 * (
                2.0 * outer(F, F)
                + I1[..., None, None, None, None] * IDENTITY4
                - np.einsum("ik,...JL->...iJkL", EYE, C)
                - np.einsum("...iL,...kJ->...iJkL", F, F)
                - np.einsum("...ik,JL->...iJkL", B, EYE)
            )
        i2 = Invariant(I2, 2.0 * (I1[..., None, None] * F - FC), second)
    if not isochoric:
        return i1, i2
    J, H = determinant_and_inverse_transpose(F)
    dJ = J[..., None, None] * H
    d2J = jacobian_second_derivative(J, H) if tangent else None
    bar1 = _scaled_by_jacobian_power(i1, -2.0 / 3.0, J, dJ, d2J)
    bar2 = None if i2 is None else _scaled_by_jacobian_power(i2, -4.0 / 3.0, J, dJ, d2J)
    return bar1, bar2


def _scaled_by_jacobian_power(
    inv: Invariant, a: float, J: np.ndarray, dJ: np.ndarray, d2J: np.ndarray | None
) -> Invariant:
    """``g = J^a I`` with first and second derivatives (product rule, module docstring)."""
    Ja = J**a
    Ja1 = a * J ** (a - 1.0)
    value = Ja * inv.value
    first = Ja[..., None, None] * inv.first + (Ja1 * inv.value)[..., None, None] * dJ
    second = None
    if inv.second is not None and d2J is not None:
        e = (..., None, None, None, None)
        second = (
            Ja[e] * inv.second
            + Ja1[e] * (outer(inv.first, dJ) + outer(dJ, inv.first))
            + (a * (a - 1.0) * J ** (a - 2.0) * inv.value)[e] * outer(dJ, dJ)
            + (Ja1 * inv.value)[e] * d2J
        )
    return Invariant(value, first, second)


def green_lagrange(F: np.ndarray) -> np.ndarray:
    """Green-Lagrange strain ``E = (F^T F - I) / 2``."""
    return 0.5 * (np.einsum("...kI,...kJ->...IJ", F, F) - EYE)
