"""Boundary conditions on named mesh boundaries (``mesh.boundaries[name]``); lengths in mm.

Dirichlet conditions (:class:`Fixed`, :class:`RigidMotion`, :class:`PrescribedDisplacement`)
prescribe the displacement of every P2 node on the boundary (vertices and curved mid-side nodes)
through ``displacement(X, t)`` with ``X`` the (3, n) reference node positions in mm and ``t`` the
load parameter (time in s, or any increasing parameter); where two Dirichlet conditions share a
node, the later one in the list wins. :class:`Spring` is an elastic foundation (a Robin condition,
optionally towards a moving anchor), :class:`Pressure` a follower pressure. Time-dependent
amplitudes are callables ``f(t)``; :func:`piecewise_linear` turns per-step values into one.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from cardiocal.errors import InputError

Amplitude = Callable[[float], float] | float


def piecewise_linear(times: Sequence[float], values: Sequence[float]) -> Callable[[float], float]:
    """Amplitude interpolating ``values`` linearly between ``times`` (held constant outside)."""
    t = np.asarray(times, dtype=float)
    v = np.asarray(values, dtype=float)
    if t.ndim != 1 or t.shape != v.shape or t.size < 1:
        raise InputError(
            None,
            "piecewise_linear",
            f"times and values must be 1-D of equal length, got {t.shape} and {v.shape}",
        )
    if np.any(np.diff(t) <= 0):
        raise InputError(None, "piecewise_linear.times", "must be strictly increasing")
    return lambda time: float(np.interp(time, t, v))


def _evaluate(amplitude: Amplitude, t: float) -> float:
    return float(amplitude(t)) if callable(amplitude) else float(amplitude)


def rotation_matrix(axis_direction: Sequence[float], angle_rad: float) -> np.ndarray:
    """Rodrigues' rotation by ``angle_rad`` about the unit vector along ``axis_direction``."""
    e = np.asarray(axis_direction, dtype=float)
    e = e / np.linalg.norm(e)
    k = np.array([[0.0, -e[2], e[1]], [e[2], 0.0, -e[0]], [-e[1], e[0], 0.0]])
    return np.eye(3) + np.sin(angle_rad) * k + (1.0 - np.cos(angle_rad)) * (k @ k)


@dataclass(frozen=True)
class Fixed:
    """Zero displacement of the listed components (0 = x, 1 = y, 2 = z) on a boundary."""

    boundary: str
    components: tuple[int, ...] = (0, 1, 2)

    def displacement(self, X: np.ndarray, t: float) -> np.ndarray:
        return np.zeros_like(X)


@dataclass(frozen=True)
class RigidMotion:
    """Rigid motion of a face: rotation ``theta(t)`` about an axis plus translation
    ``w(t)`` along it.

    ``x = X0 + R(theta) (X - X0) + w e`` with ``X0`` the axis point, ``e`` the unit axis direction
    and ``R`` the right-handed rotation about ``e`` (Zhu et al. 2014, eq. 1: the apex plane turns by
    theta about the long axis and moves by w along it; for the phantom ``X0 = (0, 0, -70)`` mm,
    ``e = (0, 0, 1)``, extension is ``w < 0``).
    """

    boundary: str
    axis_point_mm: tuple[float, float, float]
    axis_direction: tuple[float, float, float]
    theta_rad: Amplitude
    w_mm: Amplitude = 0.0
    components: tuple[int, ...] = field(default=(0, 1, 2), init=False)

    def __post_init__(self) -> None:
        if not np.linalg.norm(self.axis_direction) > 0:
            raise InputError(
                None, f"RigidMotion({self.boundary}).axis_direction", "must be a non-zero vector"
            )

    def displacement(self, X: np.ndarray, t: float) -> np.ndarray:
        x0 = np.asarray(self.axis_point_mm, dtype=float)[:, None]
        e = np.asarray(self.axis_direction, dtype=float)
        e = e / np.linalg.norm(e)
        x = (
            x0
            + rotation_matrix(e, _evaluate(self.theta_rad, t)) @ (X - x0)
            + _evaluate(self.w_mm, t) * e[:, None]
        )
        return x - X


@dataclass(frozen=True)
class PrescribedDisplacement:
    """Displacement ``function(X, t) -> (3, n)`` in mm prescribed on a boundary."""

    boundary: str
    function: Callable[[np.ndarray, float], np.ndarray]
    components: tuple[int, ...] = (0, 1, 2)

    def displacement(self, X: np.ndarray, t: float) -> np.ndarray:
        return np.asarray(self.function(X, t), dtype=float)


@dataclass(frozen=True)
class Spring:
    """Elastic foundation (Robin condition) on a face, towards an anchor that may move.

    Traction per reference area ``t = k_n ((g - u).N) N + k_t ((g - u) - ((g - u).N) N)``, energy
    ``1/2 int (k_n ((u - g).N)^2 + k_t |(u - g)_t|^2) dA`` over the reference face with unit normal
    ``N``: residual ``int k (u - g).v dA``, tangent independent of ``g``. ``anchor(X, t) -> (3, n)``
    is the anchor's displacement ``g`` in mm at the reference node positions ``X`` (3, n) and load
    ``t``; ``None`` is ``g = 0``, a support at rest (e.g. an elastic base). Stiffnesses in kPa/mm
    (traction per mm of gap); ``tangential_stiffness_kpa_per_mm=None`` takes the normal value. A
    glue layer of shear modulus ``mu_g`` and thickness ``h`` has ``k_t ~ mu_g / h``.

    Why a moving anchor: a rigid plate bonded to a solid (the plate's motion prescribed as a
    Dirichlet condition) meets the free surface at an edge where the displacement is bonded on one
    side and the traction zero on the other; in an incompressible solid the strain there is singular
    and the first element layer's strain grows with refinement. Attached by a bond of finite
    stiffness, the face carries a bounded traction instead, so the edge is a traction-traction
    wedge, regular for an interior angle below 180 degrees; the bond smooths the rigid solution over
    the length ``mu / k`` (the solid's shear modulus over the bond stiffness), and as ``k -> inf``
    the Dirichlet solution is recovered with a difference of order ``1/k``. The P2 nodal values of
    ``g`` are used, exact for a rigid motion (affine in ``X``).
    """

    boundary: str
    normal_stiffness_kpa_per_mm: float
    tangential_stiffness_kpa_per_mm: float | None = None
    anchor: Callable[[np.ndarray, float], np.ndarray] | None = None

    def __post_init__(self) -> None:
        kt = self.tangential
        for name, value in (
            ("normal_stiffness_kpa_per_mm", self.normal_stiffness_kpa_per_mm),
            ("tangential_stiffness_kpa_per_mm", kt),
        ):
            if not (np.isfinite(value) and value >= 0):
                raise InputError(
                    None,
                    f"Spring({self.boundary}).{name}",
                    f"must be a non-negative number, got {value}",
                )

    @property
    def tangential(self) -> float:
        t = self.tangential_stiffness_kpa_per_mm
        return float(self.normal_stiffness_kpa_per_mm if t is None else t)

    def anchor_displacement(self, X: np.ndarray, t: float) -> np.ndarray:
        """The anchor's displacement ``g`` (3, n) in mm at reference positions ``X``
        and load ``t``."""
        return (
            np.zeros_like(X) if self.anchor is None else np.asarray(self.anchor(X, t), dtype=float)
        )


@dataclass(frozen=True)
class Pressure:
    """Follower pressure ``pressure_kpa(t)`` on a surface: traction ``-p n`` on the
    deformed surface.

    Positive pressure pushes against the solid's outward normal (a cavity pressure inflates).
    """

    boundary: str
    pressure_kpa: Amplitude


Dirichlet = Fixed | RigidMotion | PrescribedDisplacement
BoundaryCondition = Dirichlet | Spring | Pressure
