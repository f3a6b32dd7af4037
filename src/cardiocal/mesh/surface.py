"""Closed, smooth boundary surface of a segmented body with exactly flat base and apex planes.

The base plane and the apex plane are the top and bottom faces of the slab of slices that hold
the body (the stack is planned with slab edges on the two plates). The lateral surface is the zero
iso-surface of the segmentation's signed grey-level function g (filtered intensity minus the
threshold, over the contrast, its sign forced to the mask's: sub-voxel accurate where the grey
levels carry partial-volume information, a binary mask's 0.5 iso-surface would be inscribed in its
voxel steps), optionally Gaussian-smoothed and extended past both planes by repeating the end
slices; intersecting it with the two half-spaces gives the level set

    phi(x) = min(g_sigma(x),  s (z_base - z),  s (z - z_apex)),

whose zero set is extracted by marching cubes (Lewiner et al. 2003, scikit-image) on a grid of
about ``grid_mm`` whose nodes avoid the two planes. Marching cubes bevels the sharp rims by up to
half a grid cell; vertices within half a cell of a plane are therefore moved onto it, which restores
flat faces meeting the walls at sharp edges (needed to split the surface into tagged patches).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import SimpleITK as sitk
from scipy import ndimage
from skimage import measure

from cardiocal.errors import InputError


@dataclass
class Surface:
    """Triangulated closed surface (outward-oriented), mm."""

    vertices: np.ndarray  # (n, 3)
    triangles: np.ndarray  # (m, 3)
    base_z_mm: float
    apex_z_mm: float

    def enclosed_volume_ml(self) -> float:
        """Volume by the divergence theorem, (1/6) sum over triangles of a . (b x c)."""
        a, b, c = (self.vertices[self.triangles[:, i]] for i in range(3))
        return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0 / 1000.0)


def body_surface(
    level: np.ndarray,
    reference: sitk.Image,
    sigma_mm: float,
    grid_mm: float,
    source: str = "segmentation",
) -> Surface:
    """Zero surface of the signed ``level`` (z, y, x; > 0 in the body) on the grid of
    ``reference``."""
    mask = level > 0
    direction = np.asarray(reference.GetDirection()).reshape(3, 3)
    if not np.allclose(direction, np.eye(3), atol=1e-6):
        raise InputError(
            source,
            "direction",
            "stack must be axis-aligned (identity direction), long axis along z",
        )
    spacing = np.asarray(reference.GetSpacing(), float)  # x, y, z
    origin = np.asarray(reference.GetOrigin(), float)
    slices = np.flatnonzero(mask.any(axis=(1, 2)))
    k_bottom, k_top = int(slices[0]), int(slices[-1])
    base_z = origin[2] + spacing[2] * (k_top + 0.5)
    apex_z = origin[2] + spacing[2] * (k_bottom - 0.5)

    pad_z = int(np.ceil(4.0 * sigma_mm / spacing[2])) + 2
    pad_xy = [int(np.ceil(4.0 * sigma_mm / h)) + 2 for h in spacing[:2]]
    body = level[k_bottom : k_top + 1].astype(float)
    body = np.concatenate(
        [np.repeat(body[:1], pad_z, 0), body, np.repeat(body[-1:], pad_z, 0)], axis=0
    )
    body = np.pad(body, ((0, 0), (pad_xy[1], pad_xy[1]), (pad_xy[0], pad_xy[0])), mode="edge")
    smooth = (
        ndimage.gaussian_filter(body, sigma=sigma_mm / spacing[::-1], mode="nearest")
        if sigma_mm > 0
        else body
    )
    first = origin + spacing * np.array(
        [-pad_xy[0], -pad_xy[1], k_bottom - pad_z]
    )  # centre of body[0,0,0]

    ys, xs = np.nonzero(mask[k_bottom : k_top + 1].any(axis=0))
    lo = origin[:2] + spacing[:2] * np.array([xs.min(), ys.min()]) - 3.0 * grid_mm - 2 * spacing[:2]
    hi = origin[:2] + spacing[:2] * np.array([xs.max(), ys.max()]) + 3.0 * grid_mm + 2 * spacing[:2]
    gx = np.arange(lo[0], hi[0] + grid_mm, grid_mm)
    gy = np.arange(lo[1], hi[1] + grid_mm, grid_mm)
    layers = max(2, int(round((base_z - apex_z) / grid_mm)))
    hz = (base_z - apex_z) / layers  # nodes at base + hz/2 - j hz: never on either plane
    gz = base_z + hz / 2 - hz * np.arange(layers + 2)[::-1]
    zz, yy, xx = np.meshgrid(gz, gy, gx, indexing="ij")
    index = [(c - f) / h for c, f, h in zip((zz, yy, xx), first[::-1], spacing[::-1], strict=True)]
    lateral = ndimage.map_coordinates(smooth, index, order=1, mode="nearest")
    slope = 1.0 / (2.5 * max(sigma_mm, grid_mm))
    phi = np.minimum(lateral, np.minimum(slope * (base_z - zz), slope * (zz - apex_z)))
    # keep the zero set at least a tenth of a cell away from grid nodes: no sliver triangles
    push = 0.1 * slope * grid_mm
    phi = np.where(phi >= 0.0, np.maximum(phi, push), np.minimum(phi, -push))
    phi = np.pad(phi, 1, constant_values=-1.0)

    verts, faces, _, _ = measure.marching_cubes(
        phi, level=0.0, spacing=(hz, grid_mm, grid_mm), allow_degenerate=False
    )
    start = np.array([gz[0] - hz, gy[0] - grid_mm, gx[0] - grid_mm])
    verts = (verts + start)[:, ::-1]  # (x, y, z)
    for plane in (base_z, apex_z):
        near = np.abs(verts[:, 2] - plane) <= 0.5 * hz + 1e-9
        verts[near, 2] = plane
    surface = Surface(verts, faces.astype(np.int64), float(base_z), float(apex_z))
    if surface.enclosed_volume_ml() < 0:
        surface.triangles = surface.triangles[:, ::-1].copy()
    return surface
