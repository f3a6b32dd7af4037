"""Green-Lagrange strain from an image displacement field, in cylindrical components.

With u(X) on the reference pixel grid, F = I + Grad u (central differences on the grid) and
E = (F^T F - I) / 2. An image sees the in-plane components of u only; given the through-plane
component as well (the truth run's slice), the in-plane block of the 3D Green strain is
E_ab = (F_ka F_kb - delta_ab) / 2 with k over all three components (the through-plane motion
adds (d u_n / d c_a)(d u_n / d c_b) / 2, which no long-axis image can measure).

For a long-axis slice containing the long axis, the in-plane coordinates are
(c1, c2) = (signed radial distance, z): the radial unit vector is e_r = sign(c1) e_1, so
E_rr = E_11, E_zz = E_22 and E_rz = sign(c1) E_12 (Zhu 2014, section 5.2: Err and Ezz).
"""

from __future__ import annotations

import numpy as np
from matplotlib.path import Path as PolygonPath

from cardiocal.imaging.tagged import SliceGrid


def green_strain_2d(displacement_mm: np.ndarray, grid: SliceGrid) -> np.ndarray:
    """E (..., rows, cols, 2, 2) in the slice from u (..., rows, cols, k) with components (c1, c2)
    (k = 2) or (c1, c2, normal) (k = 3; module docstring)."""
    row_mm, col_mm = grid.spacing_mm
    du_dc1 = np.gradient(displacement_mm, col_mm, axis=-2)  # along columns
    du_dc2 = np.gradient(displacement_mm, row_mm, axis=-3)  # along rows
    grad_u = np.stack([du_dc1, du_dc2], axis=-1)  # [..., i, j] = d u_i / d c_j
    deformation = grad_u + np.eye(displacement_mm.shape[-1], 2)
    return 0.5 * (np.einsum("...ki,...kj->...ij", deformation, deformation) - np.eye(2))


def long_axis_cylindrical(strain: np.ndarray, grid: SliceGrid) -> dict[str, np.ndarray]:
    """E_rr, E_zz, E_rz (..., rows, cols) of a long-axis slice whose c1 = 0 line is
    the long axis."""
    c1 = grid.pixel_centres_mm()[..., 0]
    sign = np.where(c1 >= 0, 1.0, -1.0)
    return {"Err": strain[..., 0, 0], "Ezz": strain[..., 1, 1], "Erz": sign * strain[..., 0, 1]}


def polygon_mask(grid: SliceGrid, polygon_mm: np.ndarray) -> np.ndarray:
    """Boolean (rows, cols): pixel centres inside the polygon (vertices (n, 2) in slice mm)."""
    centres = grid.pixel_centres_mm().reshape(-1, 2)
    return (
        PolygonPath(np.asarray(polygon_mm, dtype=float))
        .contains_points(centres)
        .reshape(grid.shape)
    )


def sector_mean(field: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Mean of ``field`` (..., rows, cols) over the pixels of ``mask``."""
    return field[..., mask].mean(axis=-1)
