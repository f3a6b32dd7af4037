"""The segmented tube of the coverage study puts its walls where a blurred edge's threshold puts
them, and the stage's tube fitted to it has the segmented shape.

A straight edge blurred by a Gaussian of SD s crosses the fraction f of its step at
s Phi^-1(f) from the true edge, into the brighter side for f > 1/2; a circular edge of radius R
moves a further s^2 / (2 R) towards its centre (the blurred disk's half-maximum contour). Here s
is the imaging's and the segmentation's blur together: the point-spread function (0.5 voxel),
the voxel's box (h^2 / 12) and the segmentation's Gaussian (0.7 mm), averaged over the two
in-plane axes.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import norm

from .conftest import INNER_MM, LENGTH_MM, OUTER_MM
from .segmented_tube import (
    GAUSSIAN_SIGMA_MM,
    PSF_SD_VOXELS,
    SPACING_MM,
    mesh_volume_mm3,
    segmented_walls,
)

ANGLES = np.linspace(-np.pi, np.pi, 720, endpoint=False)
#: a mean edge position over the circumference moves by a few hundredths of a mm with the noise
NOISE_MM = 0.05


def edge_blur_mm() -> float:
    variances = [
        (PSF_SD_VOXELS * h) ** 2 + h**2 / 12.0 + g**2
        for h, g in zip(SPACING_MM[:2], GAUSSIAN_SIGMA_MM[:2], strict=True)
    ]
    return float(np.sqrt(np.mean(variances)))


@pytest.mark.parametrize("fraction", [0.4, 0.5, 0.6])
def test_the_walls_sit_where_the_blurred_edge_crosses_the_threshold(fraction, tmp_path):
    walls = segmented_walls(1, tmp_path, fraction)
    s = edge_blur_mm()
    shift = s * norm.ppf(fraction)  # into the gel: the bore grows, the outside shrinks
    inner, outer = np.mean(
        [walls.radii_mm(ANGLES, np.full(ANGLES.size, z)) for z in (-30.0, -20.0, -10.0)],
        axis=(0, 2),
    )
    assert inner - INNER_MM == pytest.approx(shift - s**2 / (2 * INNER_MM), abs=NOISE_MM)
    assert outer - OUTER_MM == pytest.approx(-shift - s**2 / (2 * OUTER_MM), abs=NOISE_MM)
    assert (walls.apex_z_mm, walls.base_z_mm) == (-LENGTH_MM, 0.0)  # the slab on the plates


def test_the_fitted_tube_takes_the_segmented_walls(tube_phantom, tmp_path):
    walls = segmented_walls(2, tmp_path, 0.6)
    mesh = walls.fitted(tube_phantom)
    x, y, z = mesh.doflocs
    angle, radius = np.arctan2(y, x), np.hypot(x, y)
    inner, outer = walls.radii_mm(angle, z)
    for name, wall in (("lv_endo", inner), ("epi", outer)):
        nodes = np.unique(mesh.facets[:, mesh.boundaries[name]])
        assert np.abs(radius[nodes] - wall[nodes]).max() < 1e-9
    assert set(mesh.boundaries) == set(tube_phantom.boundaries)
    # its volume is the segmented annulus' (the wall radii averaged in their squares)
    annulus = np.pi * np.mean(outer**2 - inner**2) * LENGTH_MM
    assert mesh_volume_mm3(mesh) == pytest.approx(annulus, rel=0.01)
    assert mesh_volume_mm3(mesh) < 0.97 * np.pi * (OUTER_MM**2 - INNER_MM**2) * LENGTH_MM
