"""Boundary conditions of the phantom simulation (Zhu 2014, section 4.2.3).

The apex plane follows the measured motion: every apex-plane point rotates by theta(t) about the
long axis through the apex-plane centre O and translates by w(t) along it — eq. 1 with r the
point's distance from O. The paper prescribes this motion on the apex-plane nodes (a rigid bond of
the gel to the apex disk); the bond can instead be compliant, a Robin condition pulling the gel
towards the disk's eq. 1 motion with stiffness k (kPa/mm), which removes the strain singularity at
the rim where the driven face meets the free epicardium (:class:`cardiocal.fe.Spring`). The base
plane is fixed (the paper's model) or, as the paper suspects of the experiment, elastically
supported: a spring foundation of stiffness k (kPa/mm) per unit area.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from skfem import MeshTet2

from cardiocal.errors import ConvergenceError, InputError
from cardiocal.fe import Solution
from cardiocal.fe.boundary import Fixed, PrescribedDisplacement, Spring
from cardiocal.fe.solver import boundary_facets
from cardiocal.motion import ApexMotionTable, apex_plane_displacement


def apex_disk_displacement(motion: ApexMotionTable):
    """The apex disk's displacement ``g(X, t)`` (3, n) in mm by eq. 1 at reference points
    ``X`` (3, n)."""

    def displacement(reference_mm: np.ndarray, time_s: float) -> np.ndarray:
        w_mm, theta_rad = motion.at(time_s)
        return apex_plane_displacement(
            reference_mm.T, motion.centre_mm, float(w_mm), float(theta_rad)
        ).T

    return displacement


def apex_drive(
    motion: ApexMotionTable, boundary: str = "apex", stiffness_kpa_per_mm: float | None = None
) -> PrescribedDisplacement | Spring:
    """The apex plane driven by the fitted w(t), theta(t) through the disk's eq. 1 motion ``g``.

    ``stiffness_kpa_per_mm=None``: the paper's rigid bond, every apex-plane node follows ``g``
    (Dirichlet). A number ``k``: the compliant bond, traction ``k (g - u)`` per reference area on
    the apex face, the same ``k`` normal and tangential (a glue layer of shear modulus ``mu_g`` and
    thickness ``h``: ``k ~ mu_g / h``); the rigid bond is its limit ``k -> inf`` (difference ~ 1/k).
    """
    g = apex_disk_displacement(motion)
    if stiffness_kpa_per_mm is None:
        return PrescribedDisplacement(boundary, g)
    if not (np.isfinite(stiffness_kpa_per_mm) and stiffness_kpa_per_mm > 0):
        raise InputError(
            None,
            "phantom_fe.apex_attachment_stiffness_kpa_per_mm",
            f"must be a positive number or null, got {stiffness_kpa_per_mm}",
        )
    return Spring(boundary, float(stiffness_kpa_per_mm), anchor=g)


def apex_rim_elements(mesh: MeshTet2, boundary: str = "apex") -> np.ndarray:
    """Whether each element (n_elements,) has a vertex on the rim of the apex face: a vertex of its
    facets that also lies on another boundary facet, where the driven face meets a free surface.
    With the rigid bond the strain there is singular (``docs/phantom.md``, "The
    rigid apex bond")."""
    apex = boundary_facets(mesh, boundary)
    others = np.setdiff1d(mesh.boundary_facets(), apex)
    rim = np.intersect1d(mesh.facets[:, apex], mesh.facets[:, others])
    return np.isin(mesh.t, rim).any(axis=0)  # type: ignore[return-value]  # axis reduction gives array


def with_rim_hint(
    error: ConvergenceError,
    mesh: MeshTet2,
    stiffness_kpa_per_mm: float | None,
    boundary: str = "apex",
) -> ConvergenceError:
    """``error`` naming the rigid bond's rim and the way past it when the element whose inversion
    stopped the solve touches the rim (:func:`apex_rim_elements`); otherwise ``error`` itself."""
    if (
        stiffness_kpa_per_mm is not None
        or error.element is None
        or not apex_rim_elements(mesh, boundary)[error.element]
    ):
        return error
    return ConvergenceError(
        f"{error}; that element touches the rim of the rigidly bonded apex "
        "face, where the strain is singular: a compliant bond "
        "(phantom_fe.apex_attachment_stiffness_kpa_per_mm, "
        "e.g. 200 kPa/mm as in config/presets/paper.yaml) carries such meshes through the cycle",
        error.element,
    )


def apex_slip_mm(solution: Solution, motion: ApexMotionTable, boundary: str = "apex") -> np.ndarray:
    """Largest slip ``|u - g|`` (mm) of the apex-face nodes from the disk's eq. 1 motion at each
    step (n_steps,): zero for the rigid bond, about traction / k for a compliant one."""
    space = solution.space
    nodes = space.ubasis.get_dofs(boundary_facets(space.mesh, boundary)).all()
    g = apex_disk_displacement(motion)
    X = space.nodes_mm[:, nodes]
    return np.array(
        [
            np.linalg.norm(solution.displacement_mm[k, nodes] - g(X, t).T, axis=1).max()
            for k, t in enumerate(solution.times)
        ]
    )


@dataclass(frozen=True)
class BaseSupport:
    """The base plane: fixed when ``stiffness_kpa_per_mm`` is None, else a spring foundation
    (the same stiffness normal and tangential to the plane)."""

    stiffness_kpa_per_mm: float | None = None
    boundary: str = "base"

    def conditions(self) -> list:
        if self.stiffness_kpa_per_mm is None:
            return [Fixed(self.boundary)]
        return [Spring(self.boundary, self.stiffness_kpa_per_mm)]
