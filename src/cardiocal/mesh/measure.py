"""Cavity volumes by the divergence theorem and tetrahedral mesh quality.

Cavity volume (Gauss): for the closed surface S = endocardium + planar base cap with normal n out
of the cavity,

    V = (1/3) * integral over S of x . n dA.

The endocardial ``triangle6`` facets are isoparametric (x quadratic in the reference coordinates,
x . (x_xi x x_eta) of degree 4) and are integrated exactly with a degree-4 triangle rule; their
stored normal points out of the solid, i.e. into the cavity, so they enter with a minus sign. The
cap is the polygon of the loop nodes, fanned from its centroid; for each flat triangle the integral
is (area vector) . (centroid), and the fan is exact for a planar loop of any shape (signed areas).
Works in any configuration: pass current node positions.
"""

from __future__ import annotations

import numpy as np
from skfem.quadrature import get_quadrature
from skfem.refdom import RefTri


def _p2_triangle(xi: np.ndarray, eta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Shape functions of ``triangle6`` (corners, then edges (0,1), (1,2), (2,0))
    and derivatives."""
    l0 = 1.0 - xi - eta
    n = np.array(
        [
            l0 * (2 * l0 - 1),
            xi * (2 * xi - 1),
            eta * (2 * eta - 1),
            4 * l0 * xi,
            4 * xi * eta,
            4 * eta * l0,
        ]
    )
    dxi = np.array([1 - 4 * l0, 4 * xi - 1, 0 * xi, 4 * (l0 - xi), 4 * eta, -4 * eta])
    deta = np.array([1 - 4 * l0, 0 * xi, 4 * eta - 1, -4 * xi, 4 * xi, 4 * (l0 - eta)])
    return n, dxi, deta


def flux_of_position(points: np.ndarray, facets6: np.ndarray) -> float:
    """(1/3) * integral of x . n over ``triangle6`` facets (normal by the corner order)."""
    (xi, eta), weights = get_quadrature(RefTri, 4)
    n, dxi, deta = _p2_triangle(xi, eta)
    x = points[facets6]  # (nf, 6, 3)
    pos = np.einsum("aq,fad->fqd", n, x)
    t1 = np.einsum("aq,fad->fqd", dxi, x)
    t2 = np.einsum("aq,fad->fqd", deta, x)
    return float(np.einsum("fqd,fqd,q->", pos, np.cross(t1, t2), weights) / 3.0)


def cap_flux(points: np.ndarray, loop: np.ndarray) -> float:
    """(1/3) * integral of x . n over the planar cap bounded by ``loop``
    (counter-clockwise from +z)."""
    ring = points[loop]
    centre = ring.mean(axis=0)
    a, b = ring, np.roll(ring, -1, axis=0)
    area_vectors = 0.5 * np.cross(a - centre, b - centre)
    centroids = (a + b + centre) / 3.0
    return float(np.einsum("ij,ij->", area_vectors, centroids) / 3.0)


def cavity_volume_ml(points: np.ndarray, endo6: np.ndarray, loop: np.ndarray) -> float:
    """Volume (mL) enclosed by an endocardium (facets oriented out of the solid) and
    its base cap."""
    return (cap_flux(points, loop) - flux_of_position(points, endo6)) / 1000.0


def solid_volume_ml(points: np.ndarray, boundary6: np.ndarray) -> float:
    """Volume (mL) of the solid from its whole boundary (``triangle6``, normal out of the solid)."""
    return flux_of_position(points, boundary6) / 1000.0


def tet_quality(points: np.ndarray, tetra10: np.ndarray) -> dict[str, np.ndarray]:
    """Per-element signed volume (mm^3), minimum dihedral angle (deg) and radius ratio.

    Radius ratio rho = 3 r_in / R_circ (1 for the regular tetrahedron, 0 for a degenerate one);
    r_in = 3V / (sum of face areas), R_circ from |a^2 (b x c) + b^2 (c x a) + c^2 (a x b)| / (12 V)
    with a, b, c the edges from one corner.
    """
    p0, p1, p2, p3 = (points[tetra10[:, i]] for i in range(4))
    a, b, c = p1 - p0, p2 - p0, p3 - p0
    volume = np.einsum("ij,ij->i", a, np.cross(b, c)) / 6.0
    faces = [(p1, p2, p3), (p0, p2, p3), (p0, p1, p3), (p0, p1, p2)]
    normals = [np.cross(q - p, r - p) for p, q, r in faces]
    areas = np.array([0.5 * np.linalg.norm(nv, axis=1) for nv in normals])
    r_in = 3.0 * np.abs(volume) / areas.sum(axis=0)
    num = (
        np.einsum("ij,ij->i", a, a)[:, None] * np.cross(b, c)
        + np.einsum("ij,ij->i", b, b)[:, None] * np.cross(c, a)
        + np.einsum("ij,ij->i", c, c)[:, None] * np.cross(a, b)
    )
    r_circ = np.linalg.norm(num, axis=1) / (12.0 * np.abs(volume))
    # dihedral angle along the edge shared by faces i and j: pi - angle between outward normals
    outward = []
    for k, nv in enumerate(normals):
        opposite = [p0, p1, p2, p3][k]
        sign = np.sign(np.einsum("ij,ij->i", nv, faces[k][0] - opposite))[:, None]
        outward.append(sign * nv / np.linalg.norm(nv, axis=1)[:, None])
    dihedral = []
    for i in range(4):
        for j in range(i + 1, 4):
            cosine = np.clip(np.einsum("ij,ij->i", outward[i], outward[j]), -1.0, 1.0)
            dihedral.append(180.0 - np.degrees(np.arccos(cosine)))
    return {
        "volume_mm3": volume,
        "min_dihedral_deg": np.min(dihedral, axis=0),
        "radius_ratio": 3.0 * r_in / r_circ,
    }


def quality_table(points: np.ndarray, tetra10: np.ndarray) -> dict[str, float]:
    """Summary of :func:`tet_quality` and of the curved elements' Jacobian ratio
    (:func:`cardiocal.mesh.tetra.jacobian_ratio`): counts, extremes and percentiles."""
    from cardiocal.mesh.tetra import jacobian_ratio

    q = tet_quality(points, tetra10)
    curved = jacobian_ratio(np.asarray(points, float), np.asarray(tetra10))
    rho, dihedral = q["radius_ratio"], q["min_dihedral_deg"]
    table: dict[str, float] = {
        "elements": int(len(tetra10)),
        "nodes": int(len(np.unique(tetra10))),
        "inverted_elements": int(np.count_nonzero(q["volume_mm3"] <= 0)),
        "min_dihedral_deg": float(dihedral.min()),
        "dihedral_p1_deg": float(np.percentile(dihedral, 1)),
        "min_radius_ratio": float(rho.min()),
        "min_jacobian_ratio": float(curved.min()),
        "jacobian_ratio_p1": float(np.percentile(curved, 1)),
    }
    for p in (1, 5, 25, 50, 75):
        table[f"radius_ratio_p{p}"] = float(np.percentile(rho, p))
    for lo, hi in ((0.0, 0.1), (0.1, 0.3), (0.3, 0.5), (0.5, 0.7), (0.7, 0.9), (0.9, 1.0001)):
        table[f"radius_ratio_{lo:.1f}_{min(hi, 1.0):.1f}_fraction"] = float(
            np.mean((rho >= lo) & (rho < hi))
        )
    return table
