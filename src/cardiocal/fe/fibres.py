"""Fibre fields: one orthonormal frame (fibre f, sheet s, sheet-normal n) per element and
quadrature point.

A :class:`FibreField` is evaluated where the solver evaluates the material, at the quadrature
points of :class:`~cardiocal.fe.assembly.MixedSpace` (build it with the solver's
``Options.quadrature_order``), and indexed by the assembly's element chunks (``cells``).

* :func:`uniform_fibres`: the same frame everywhere (Land et al. 2015, problem 1: f along the beam).
* :func:`ellipsoid_fibres`: the rule-based field of the truncated ellipsoid (Land et al. 2015,
  problem 3). Each point lies on exactly one ellipsoid of the family

      x = r_s(t) sin(mu) cos(theta),  y = r_s(t) sin(mu) sin(theta),  z = -r_l(t) cos(mu),
      r_s(t) = r_s,endo + t (r_s,epi - r_s,endo),  r_l(t) = r_l,endo + t (r_l,epi - r_l,endo),

  which defines the transmural coordinate t (0 endocardium, 1 epicardium), the longitudinal
  angle mu (0 at the apex) and the circumferential angle theta. With the unit tangents
  ``e_mu = dx/dmu / |dx/dmu|`` (apex to base) and ``e_theta`` (counter-clockwise about +z), the
  helix angle ``alpha(t) = alpha_endo + t (alpha_epi - alpha_endo)`` (linear through the wall;
  +90 to -90 degrees in the benchmark) gives

      f = cos(alpha) e_theta + sin(alpha) e_mu,   s = -sin(alpha) e_theta + cos(alpha) e_mu,
      n = e_theta x e_mu  (outward normal to the ellipsoid through the point).

  This is the benchmark's own definition (S. Land, "Cardiac mechanics benchmark: problem
  definitions", problem 3): with the parametrisation ``x = (r_s sin u cos v, r_s sin u sin v,
  r_l cos u)``, ``u in [-pi, -arccos(5/r_l)]``, it sets
  ``f = n(dx/du) sin(alpha) + n(dx/dv) cos(alpha)``, ``n(v) = v/|v|``, ``alpha = 90 - 180 t``
  degrees; with ``u = mu - pi``, ``v = theta + pi`` the derivatives are ``dx/dmu`` and
  ``dx/dtheta`` above, so ``n(dx/du) = e_mu`` and ``n(dx/dv) = e_theta`` (tested against that
  formula).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import partial

import numpy as np
from skfem import CellBasis, ElementTetP2, MeshTet2

from cardiocal.errors import InputError


@dataclass(frozen=True)
class FibreField:
    """Frames with rows (f, s, n): shape (3, 3) for a uniform field, (n_elements, n_quadrature,
    3, 3) otherwise.

    ``rule`` (optional): the field's definition, reference points (3, ...) -> frames (..., 3, 3),
    used by :meth:`sample` away from the quadrature points (post-processing at arbitrary points).
    """

    data: np.ndarray
    rule: Callable[[np.ndarray], np.ndarray] | None = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        d = np.asarray(self.data, dtype=float)
        if d.shape[-2:] != (3, 3) or d.ndim not in (2, 4):
            raise InputError(
                None,
                "fibres",
                f"frames must have shape (3, 3) or (n_elements, n_quadrature, 3, 3), got {d.shape}",
            )
        gram = np.einsum("...aI,...bI->...ab", d, d)
        if not np.allclose(gram, np.eye(3), atol=1e-8):
            raise InputError(None, "fibres", "every frame (f, s, n) must be orthonormal")
        object.__setattr__(self, "data", d)

    @property
    def uniform(self) -> bool:
        return self.data.ndim == 2

    def frames(
        self, cells: slice | np.ndarray | None, shape: tuple[int, ...], any_frame: bool = False
    ) -> np.ndarray:
        """Frames broadcast to ``shape + (3, 3)`` for the elements ``cells`` (all elements if None).

        ``any_frame``: the caller's result does not depend on the frame (a law at ``F = I``), so a
        non-uniform field may be evaluated away from its quadrature points (the solver's
        reference state).
        """
        if self.uniform:
            return np.broadcast_to(self.data, tuple(shape) + (3, 3))
        frames = self.data if cells is None else self.data[cells]
        if frames.shape[:-2] == tuple(shape):
            return frames
        if cells is None and any_frame:
            return np.broadcast_to(self.data[0, 0], tuple(shape) + (3, 3))
        raise InputError(
            None,
            "fibres",
            f"the field holds {self.data.shape[1]} quadrature points per element for "
            f"{self.data.shape[0]} elements, the law was evaluated on "
            f"{tuple(shape)}: build it on the solver's mesh with its quadrature_order",
        )

    def sample(
        self, points_mm: np.ndarray, cells: np.ndarray, quadrature_points_mm: np.ndarray
    ) -> FibreField:
        """The field at reference points (3, n) inside the elements ``cells`` (n,),
        shaped (n, 1, 3, 3).

        Uniform: itself. With a ``rule``: the rule at the points. Otherwise the frame of the
        quadrature point nearest to each point in its element (``quadrature_points_mm``, (3,
        n_elements, n_quadrature), where the data lives): the field as the solver saw it there.
        """
        if self.uniform:
            return self
        points = np.asarray(points_mm, dtype=float)
        if self.rule is not None:
            return FibreField(self.rule(points)[:, None], self.rule)
        cells = np.asarray(cells)
        distance = np.linalg.norm(quadrature_points_mm[:, cells, :] - points[:, :, None], axis=0)
        return FibreField(self.data[cells, np.argmin(distance, axis=1)][:, None])


def uniform_fibres(
    fibre: Sequence[float] = (1.0, 0.0, 0.0), sheet: Sequence[float] = (0.0, 1.0, 0.0)
) -> FibreField:
    """The same frame everywhere: unit fibre ``fibre``, sheet ``sheet`` made orthogonal to it,
    ``n = f x s``."""
    f = np.asarray(fibre, dtype=float)
    s = np.asarray(sheet, dtype=float)
    if not np.linalg.norm(f) > 0:
        raise InputError(None, "fibres.fibre", "must be a non-zero vector")
    f = f / np.linalg.norm(f)
    s = s - (s @ f) * f
    if not np.linalg.norm(s) > 1e-12:
        raise InputError(None, "fibres.sheet", "must not be parallel to the fibre")
    s = s / np.linalg.norm(s)
    return FibreField(np.stack([f, s, np.cross(f, s)]))


@dataclass(frozen=True)
class TruncatedEllipsoid:
    """The benchmark ventricle (Land et al. 2015, problems 2 and 3): radii in mm, base plane
    ``z = base_z_mm``, apex at -z."""

    short_endo_mm: float = 7.0
    short_epi_mm: float = 10.0
    long_endo_mm: float = 17.0
    long_epi_mm: float = 20.0
    base_z_mm: float = 5.0

    def radii(self, t: float | np.ndarray) -> tuple[np.ndarray | float, np.ndarray | float]:
        """Short and long radius of the ellipsoid of transmural coordinate ``t``."""
        rs = self.short_endo_mm + t * (self.short_epi_mm - self.short_endo_mm)
        rl = self.long_endo_mm + t * (self.long_epi_mm - self.long_endo_mm)
        return rs, rl

    def coordinates(
        self, points_mm: np.ndarray, bisections: int = 60
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(t, mu, theta)`` of points (3, ...): t by bisection of
        ``r^2/r_s(t)^2 + z^2/r_l(t)^2 = 1``.

        The left side decreases with t; points a rounding error outside the wall get t
        clipped to [0, 1].
        """
        x, y, z = points_mm
        r2 = x**2 + y**2
        lo = np.full(x.shape, -0.5)
        hi = np.full(x.shape, 1.5)
        for _ in range(bisections):
            mid = 0.5 * (lo + hi)
            rs, rl = self.radii(mid)
            outside = r2 / rs**2 + z**2 / rl**2 > 1.0
            lo = np.where(outside, mid, lo)
            hi = np.where(outside, hi, mid)
        t = np.clip(0.5 * (lo + hi), 0.0, 1.0)
        rs, rl = self.radii(t)
        mu = np.arctan2(np.sqrt(r2) / rs, -z / rl)
        theta = np.arctan2(y, x)
        return t, mu, theta

    def frames(
        self, points_mm: np.ndarray, helix_endo_deg: float, helix_epi_deg: float
    ) -> np.ndarray:
        """Frames (..., 3, 3) with rows (f, s, n) at points (3, ...) (module docstring)."""
        t, mu, theta = self.coordinates(points_mm)
        rs, rl = self.radii(t)
        e_mu = np.stack(
            [rs * np.cos(mu) * np.cos(theta), rs * np.cos(mu) * np.sin(theta), rl * np.sin(mu)],
            axis=-1,
        )
        e_mu /= np.linalg.norm(e_mu, axis=-1, keepdims=True)
        e_theta = np.stack([-np.sin(theta), np.cos(theta), np.zeros_like(theta)], axis=-1)
        alpha = np.deg2rad(helix_endo_deg + t * (helix_epi_deg - helix_endo_deg))[..., None]
        f = np.cos(alpha) * e_theta + np.sin(alpha) * e_mu
        s = -np.sin(alpha) * e_theta + np.cos(alpha) * e_mu
        return np.stack([f, s, np.cross(e_theta, e_mu)], axis=-2)


def quadrature_points(mesh: MeshTet2, quadrature_order: int) -> np.ndarray:
    """Reference positions (3, n_elements, n_quadrature) of the solver's quadrature points (mm)."""
    return np.asarray(
        CellBasis(mesh, ElementTetP2(), intorder=quadrature_order).global_coordinates()
    )


def ellipsoid_fibres(
    mesh: MeshTet2,
    quadrature_order: int,
    geometry: TruncatedEllipsoid = TruncatedEllipsoid(),
    helix_endo_deg: float = 90.0,
    helix_epi_deg: float = -90.0,
) -> FibreField:
    """The rule-based field at the quadrature points of ``mesh`` (benchmark defaults: +90 to -90
    degrees), with the rule itself for evaluation elsewhere."""
    rule = partial(geometry.frames, helix_endo_deg=helix_endo_deg, helix_epi_deg=helix_epi_deg)
    return FibreField(rule(quadrature_points(mesh, quadrature_order)), rule)
