"""Cardiac material laws with a fibre field, and active stress along the fibres; kPa, mm.

Each law is a frozen dataclass with the solver's one method ``stress_and_tangent(F, isochoric,
tangent, cells, load)`` (:mod:`cardiocal.fe.materials`); the fibre field
(:class:`~cardiocal.fe.fibres.FibreField`) holds one orthonormal frame ``(f, s, n)`` per element and
quadrature point, indexed with ``cells``. The laws are written in the second Piola-Kirchhoff stress
``S = dW/dE`` and the material tangent ``CC = dS/dE`` (E = (F^T F - I)/2); the first
Piola-Kirchhoff stress and its tangent follow (Holzapfel 2000, chapter 6)

    P = F S,    A_iJkL = d_ik S_JL + F_iM CC_MJNL F_kN.

By default (``deviatoric=True``) a passive law is evaluated at ``F_bar = J^(-1/3) F``
(deviatoric-volumetric split, :func:`isochoric_split`), as the benchmark's codes do (e.g. the
Simula-FEniCS entry, Land et al. 2015); the hydrostatic part is the mixed formulation's pressure
field, exactly incompressible (``bulk_modulus_kpa=None``, J = 1 weakly) or penalised. In the
continuum J = 1 and both forms agree; discretely they do not: with W(E) of C itself, the
exactly incompressible P2/P1 inflation of the benchmark ventricle stalled near 2 kPa (pointwise J
down to 0.44 at apical quadrature points, Newton wandering), with the split it converges.

* :class:`Guccione`: W = C/2 (exp(Q) - 1), Q = bf E11^2 + bt (E22^2 + E33^2 + 2 E23^2)
  + 2 bfs (E12^2 + E13^2) in the fibre frame (Guccione, McCulloch & Waldman 1991; as used by
  Land et al. 2015).
* :class:`HolzapfelOgden`: W = a/2b (exp(b (I1 - 3)) - 1)
  + sum_{i=f,s} a_i/2b_i (exp(b_i (I4i - 1)^2) - 1) + a_fs/2b_fs (exp(b_fs I8fs^2) - 1), fibre and
  sheet terms only in tension (I4i > 1) (Holzapfel & Ogden 2009).
* :class:`ActiveStress`: S_a = T_a(t) f0 x f0 (Land et al. 2015, problem 3), the stress of the
  energy T_a/2 (I4f - 1) at fixed T_a; its tangent is ``A_iJkL = T_a d_ik f_J f_L``.
* :class:`CardiacModel`: a passive law plus an optional active stress, summed.

:func:`with_fibres` rebuilds any law with its fibre fields replaced (post-processing evaluates
the law at points away from the solver's quadrature points).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, fields, is_dataclass, replace
from typing import TypeAlias

import numpy as np

from cardiocal.errors import InputError
from cardiocal.fe.fibres import FibreField
from cardiocal.fe.kinematics import EYE, green_lagrange

Cells: TypeAlias = slice | np.ndarray | None
Amplitude = Callable[[float], float] | float


def _amplitude(value: Amplitude, t: float) -> float:
    return float(value(t)) if callable(value) else float(value)


def _bar(F: np.ndarray) -> np.ndarray:
    """``F_bar = J^(-1/3) F``."""
    return np.linalg.det(F)[..., None, None] ** (-1.0 / 3.0) * F


def _with_split(law_stress, F: np.ndarray, split: bool, tangent: bool, cells: Cells):
    """The law's ``(P, A)`` at F, or, with ``split``, of ``W(F_bar)`` by :func:`isochoric_split`."""
    if not split:
        return law_stress(F, tangent, cells)
    P_bar, A_bar = law_stress(_bar(F), tangent, cells)
    return isochoric_split(F, P_bar, A_bar)


def _positive(owner: str, **values: float) -> None:
    for name, value in values.items():
        if not (np.isfinite(value) and value > 0):
            raise InputError(None, f"{owner}.{name}", f"must be a positive number, got {value}")


def _undeformed(F: np.ndarray) -> bool:
    """``F = I`` everywhere: the passive stresses do not depend on the fibre frame there
    (Guccione: S = 0; Holzapfel-Ogden: S = a I), so the solver's reference state needs no cells."""
    return bool(np.array_equal(F, np.broadcast_to(EYE, F.shape)))


def isochoric_split(
    F: np.ndarray, P_bar: np.ndarray, A_bar: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray | None]:
    """Stress and tangent of ``W(F_bar)``, ``F_bar = g F``, ``g = J^(-1/3)``, from the law's
    ``P_bar``, ``A_bar`` at F_bar.

    With ``H = F^-T``, ``beta = P_bar : F`` and ``dF_bar/dF = g (I - F x H / 3)`` (Holzapfel
    2000, section 6.4):

        P = g (P_bar - beta H / 3)
        A = g (AG - H x dbeta / 3 + beta/3 H_kN H_mL) - g/3 (P_bar - beta H / 3) x H,
        AG = g (A_bar - (A_bar : F) x H / 3),  dbeta = F : AG + P_bar.
    """
    from cardiocal.fe.kinematics import determinant_and_inverse_transpose, outer

    J, H = determinant_and_inverse_transpose(F)
    g = J ** (-1.0 / 3.0)
    e2, e4 = (..., None, None), (..., None, None, None, None)
    beta = np.einsum("...ab,...ab->...", P_bar, F)
    deviatoric = P_bar - (beta / 3.0)[e2] * H
    P = g[e2] * deviatoric
    if A_bar is None:
        return P, None
    AG = g[e4] * (A_bar - outer(np.einsum("...kLcd,...cd->...kL", A_bar, F), H) / 3.0)
    dbeta = np.einsum("...ab,...abmN->...mN", F, AG) + P_bar
    A = g[e4] * (
        AG - outer(H, dbeta) / 3.0 + (beta / 3.0)[e4] * np.einsum("...kN,...mL->...kLmN", H, H)
    )
    A -= (g / 3.0)[e4] * outer(deviatoric, H)
    return P, A


def first_piola_from_second(
    F: np.ndarray, S: np.ndarray, CC: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray | None]:
    """``P = F S`` and ``A_iJkL = d_ik S_JL + F_iM CC_MJNL F_kN`` (CC with the minor symmetries)."""
    P = F @ S
    if CC is None:
        return P, None
    A = np.einsum("...iM,...MJNL,...kN->...iJkL", F, CC, F, optimize=True)
    A += EYE[:, None, :, None] * S[..., None, :, None, :]
    return P, A


def _symmetric_outer(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``(a_IK b_JL + a_IL b_JK) / 2`` laid out as [I, J, K, L]: the minor-symmetric product."""
    return 0.5 * (np.einsum("...IK,...JL->...IJKL", a, b) + np.einsum("...IL,...JK->...IJKL", a, b))


@dataclass(frozen=True)
class Guccione:
    """Transversely isotropic Guccione law (module docstring); ``c_kpa`` in kPa,
    exponents dimensionless.

    ``bf = bt = bfs`` is isotropic (``Q = b E : E``), as in Land et al. (2015) problem 2.
    """

    c_kpa: float
    bf: float
    bt: float
    bfs: float
    fibres: FibreField
    #: evaluate W at F_bar = J^(-1/3) F (deviatoric-volumetric split, as the benchmark's codes do)
    deviatoric: bool = True

    def __post_init__(self) -> None:
        _positive("Guccione", c_kpa=self.c_kpa, bf=self.bf, bt=self.bt, bfs=self.bfs)

    @property
    def weights(self) -> np.ndarray:
        """``w_ab`` with ``Q = sum_ab w_ab E'_ab^2`` in the fibre frame (f, s, n)."""
        bf, bt, bfs = self.bf, self.bt, self.bfs
        return np.array([[bf, bfs, bfs], [bfs, bt, bt], [bfs, bt, bt]])

    def _local(self, F: np.ndarray, cells: Cells) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        R = self.fibres.frames(cells, F.shape[:-2], any_frame=_undeformed(F))  # rows f, s, n
        E = np.einsum("...aI,...IJ,...bJ->...ab", R, green_lagrange(F), R)
        Q = np.einsum("ab,...ab->...", self.weights, E * E)
        return R, E, Q

    def energy(self, F: np.ndarray, cells: Cells = None) -> np.ndarray:
        """Strain energy density (kPa) at deformation gradients ``F``."""
        _, _, Q = self._local(_bar(F) if self.deviatoric else F, cells)
        return 0.5 * self.c_kpa * np.expm1(Q)

    def stress_and_tangent(
        self,
        F: np.ndarray,
        isochoric: bool,
        tangent: bool = True,
        cells: Cells = None,
        load: float = 0.0,
    ):
        return _with_split(
            self._stress_and_tangent, F, isochoric or self.deviatoric, tangent, cells
        )

    def _stress_and_tangent(self, F: np.ndarray, tangent: bool, cells: Cells):
        R, E, Q = self._local(F, cells)
        scale = self.c_kpa * np.exp(Q)
        G = np.einsum("...aI,...ab,...bJ->...IJ", R, self.weights * E, R)  # (w o E') rotated back
        S = scale[..., None, None] * G
        CC = None
        if tangent:
            # CC = C e^Q [2 G x G + sum_ab w_ab sym(r_a r_a x r_b r_b)], r_a the frame vectors
            M = R[..., :, :, None] * R[..., :, None, :]  # (..., a, I, K) = r_aI r_aK
            CC = 2.0 * np.einsum("...IJ,...KL->...IJKL", G, G)
            w = self.weights
            for a in range(3):
                for b in range(3):
                    CC += w[a, b] * _symmetric_outer(M[..., a, :, :], M[..., b, :, :])
            CC *= scale[..., None, None, None, None]
        return first_piola_from_second(F, S, CC)


@dataclass(frozen=True)
class HolzapfelOgden:
    """Orthotropic Holzapfel-Ogden law (module docstring); moduli ``a*`` in kPa, exponents
    ``b*`` dimensionless.

    The fibre and sheet terms act only in tension (``I4 > 1``). Defaults: Holzapfel & Ogden (2009),
    their fit to the shear data of Dokos et al. (2002).
    """

    fibres: FibreField
    a_kpa: float = 0.059
    b: float = 8.023
    af_kpa: float = 18.472
    bf: float = 16.026
    as_kpa: float = 2.481
    bs: float = 11.120
    afs_kpa: float = 0.216
    bfs: float = 11.436
    #: evaluate W at F_bar = J^(-1/3) F (deviatoric-volumetric split)
    deviatoric: bool = True

    def __post_init__(self) -> None:
        _positive(
            "HolzapfelOgden",
            a_kpa=self.a_kpa,
            b=self.b,
            af_kpa=self.af_kpa,
            bf=self.bf,
            as_kpa=self.as_kpa,
            bs=self.bs,
            afs_kpa=self.afs_kpa,
            bfs=self.bfs,
        )

    def _invariants(self, F: np.ndarray, cells: Cells):
        R = self.fibres.frames(cells, F.shape[:-2], any_frame=_undeformed(F))
        f, s = R[..., 0, :], R[..., 1, :]
        C = np.einsum("...kI,...kJ->...IJ", F, F)
        I1 = np.einsum("...II->...", C)
        I4f = np.einsum("...I,...IJ,...J->...", f, C, f)
        I4s = np.einsum("...I,...IJ,...J->...", s, C, s)
        I8 = np.einsum("...I,...IJ,...J->...", f, C, s)
        return f, s, I1, I4f, I4s, I8

    def energy(self, F: np.ndarray, cells: Cells = None) -> np.ndarray:
        """Strain energy density (kPa) at deformation gradients ``F``."""
        _, _, I1, I4f, I4s, I8 = self._invariants(_bar(F) if self.deviatoric else F, cells)
        ef = np.maximum(I4f - 1.0, 0.0)
        es = np.maximum(I4s - 1.0, 0.0)
        return (
            self.a_kpa / (2 * self.b) * np.expm1(self.b * (I1 - 3.0))
            + self.af_kpa / (2 * self.bf) * np.expm1(self.bf * ef**2)
            + self.as_kpa / (2 * self.bs) * np.expm1(self.bs * es**2)
            + self.afs_kpa / (2 * self.bfs) * np.expm1(self.bfs * I8**2)
        )

    def stress_and_tangent(
        self,
        F: np.ndarray,
        isochoric: bool,
        tangent: bool = True,
        cells: Cells = None,
        load: float = 0.0,
    ):
        return _with_split(
            self._stress_and_tangent, F, isochoric or self.deviatoric, tangent, cells
        )

    def _stress_and_tangent(self, F: np.ndarray, tangent: bool, cells: Cells):
        f, s, I1, I4f, I4s, I8 = self._invariants(F, cells)
        # S = 2 sum_k W_k dI_k/dC, CC = 4 sum_k W_kk dI_k/dC x dI_k/dC (each term has one invariant)
        e1 = self.a_kpa / 2 * np.exp(self.b * (I1 - 3.0))
        ef = np.maximum(I4f - 1.0, 0.0)
        es = np.maximum(I4s - 1.0, 0.0)
        xf = self.af_kpa * np.exp(self.bf * ef**2)
        xs = self.as_kpa * np.exp(self.bs * es**2)
        x8 = self.afs_kpa * np.exp(self.bfs * I8**2)
        ff = f[..., :, None] * f[..., None, :]
        ss = s[..., :, None] * s[..., None, :]
        fs = 0.5 * (f[..., :, None] * s[..., None, :] + s[..., :, None] * f[..., None, :])
        e2 = (..., None, None)
        S = 2 * (e1[e2] * EYE + (xf * ef)[e2] * ff + (xs * es)[e2] * ss + (x8 * I8)[e2] * fs)
        CC = None
        if tangent:
            e4 = (..., None, None, None, None)
            w11 = self.b * e1
            w4f = np.where(I4f > 1.0, xf * (1.0 + 2 * self.bf * ef**2), 0.0)
            w4s = np.where(I4s > 1.0, xs * (1.0 + 2 * self.bs * es**2), 0.0)
            w88 = x8 * (1.0 + 2 * self.bfs * I8**2)
            CC = 4 * (
                w11[e4] * np.einsum("IJ,KL->IJKL", EYE, EYE)
                + w4f[e4] * np.einsum("...IJ,...KL->...IJKL", ff, ff)
                + w4s[e4] * np.einsum("...IJ,...KL->...IJKL", ss, ss)
                + w88[e4] * np.einsum("...IJ,...KL->...IJKL", fs, fs)
            )
        return first_piola_from_second(F, S, CC)


@dataclass(frozen=True)
class ActiveStress:
    """Active tension ``tension_kpa(t)`` along the reference fibres: ``S_a = T_a f0 x f0`` (kPa)."""

    tension_kpa: Amplitude
    fibres: FibreField

    def stress_and_tangent(
        self,
        F: np.ndarray,
        isochoric: bool,
        tangent: bool = True,
        cells: Cells = None,
        load: float = 0.0,
    ):
        ta = _amplitude(self.tension_kpa, load)
        f = self.fibres.frames(cells, F.shape[:-2], any_frame=ta == 0.0)[..., 0, :]
        S = ta * f[..., :, None] * f[..., None, :]
        if not tangent:
            return F @ S, None
        return F @ S, np.broadcast_to(
            EYE[:, None, :, None] * S[..., None, :, None, :], F.shape + (3, 3)
        ).copy()


@dataclass(frozen=True)
class CardiacModel:
    """A passive law plus an optional :class:`ActiveStress`: stresses and tangents add."""

    passive: Guccione | HolzapfelOgden
    active: ActiveStress | None = None

    def stress_and_tangent(
        self,
        F: np.ndarray,
        isochoric: bool,
        tangent: bool = True,
        cells: Cells = None,
        load: float = 0.0,
    ):
        P, A = self.passive.stress_and_tangent(F, isochoric, tangent, cells, load)
        if self.active is not None:
            Pa, Aa = self.active.stress_and_tangent(F, isochoric, tangent, cells, load)
            P = P + Pa
            A = None if A is None else A + Aa
        return P, A


def with_fibres(law, sample: Callable[[FibreField], FibreField]):
    """``law`` with every :class:`FibreField` it holds (also inside a :class:`CardiacModel`)
    replaced by ``sample(field)``; a law without fibres (the isotropic laws) is
    returned as it is."""
    if not is_dataclass(law):
        return law
    changes = {}
    for item in fields(law):
        value = getattr(law, item.name)
        if isinstance(value, FibreField):
            changes[item.name] = sample(value)
        elif is_dataclass(value):
            changes[item.name] = with_fibres(value, sample)
    return replace(law, **changes) if changes else law  # type: ignore[type-var]  # not a class
