"""The coverage cases' stage mesh as a user's run makes it: the truth's tube imaged, segmented and
meshed, with its own draw of the imaging and of the segmentation's threshold.

The tube of tests/phantom/conftest.py (inner radius 10 mm, outer 20 mm, -40 <= z <= 0) in a water
tank, imaged with the shipped protocol's in-plane voxels (1.3 x 1.0 mm), 2 mm slices, contrast
(gel 1000, water 350), point-spread function and Rician noise
(:func:`cardiocal.imaging.mri.render_stack`; no coil bias, so no bias correction), the slab planned
on the two plates (the tube's 20 slices, two of water on either side). Each seed draws the noise, a
sub-voxel in-plane placement of the grid and the threshold, a fraction in
:data:`THRESHOLD_FRACTIONS` of the way from the water's signal to the gel's (half-maximum, the
shipped default, is 0.5). The stack is segmented with :func:`cardiocal.imaging.segment.segment`
(one cavity), its surface extracted by :func:`cardiocal.mesh.surface.body_surface` and meshed by
:func:`cardiocal.mesh.tetra.tetrahedralize` at the stage's element size and, for the stage's mesh
error, a finer one: the same calls as the workflow's rules ``segment_mri`` and ``build_mesh``, the
tube's facets then named by where they lie (the phantom's tagger expects two cavities).

The geometry error is then whatever the imaging and the threshold make of the tube, not a shape
the stage's own geometry term writes: a threshold above half-maximum moves both walls into the gel
(a thinner wall, a larger bore), noise and partial volume roughen them.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.interpolate import RegularGridInterpolator
from skfem import MeshTet2

from cardiocal.imaging.mri import render_stack, write_nifti
from cardiocal.imaging.segment import SegmentationParams, segment

from .conftest import INNER_MM, LENGTH_MM, OUTER_MM

GEL_SIGNAL, WATER_SIGNAL, NOISE_SD = 1000.0, 350.0, 25.0
SPACING_MM = (1.3, 1.0, 2.0)
PSF_SD_VOXELS = 0.5
SUBSAMPLES = (3, 3, 4)
#: the threshold's defensible range, as a fraction of the way from water to gel signal
THRESHOLD_FRACTIONS = (0.4, 0.6)
#: in-plane Gaussian of the segmentation (the shipped config's ``mesh.segmentation``)
GAUSSIAN_SIGMA_MM = (0.7, 0.7, 0.0)


@dataclass(frozen=True)
class SegmentedTube:
    """One case's stage tube and its refined tube fitted to its segmentation, and the geometry
    error that segmentation made (:func:`walls_error`)."""

    mesh: MeshTet2
    refined: MeshTet2
    error: dict[str, float]


def tube_stack(seed: int):
    """The tube's magnitude stack of ``seed`` (module docstring)."""
    rng = np.random.default_rng([seed, 31])
    offset = rng.uniform(0.0, 1.0, 2) * np.asarray(SPACING_MM[:2])
    half_width = OUTER_MM + 8.0
    shape = tuple(int(np.ceil(2 * half_width / h)) for h in SPACING_MM[:2]) + (
        int(round(LENGTH_MM / SPACING_MM[2])) + 4,
    )
    first = (
        -half_width + offset[0],
        -half_width + offset[1],
        -LENGTH_MM - 1.5 * SPACING_MM[2],
    )

    def signal(points: np.ndarray) -> np.ndarray:
        r = np.hypot(points[..., 0], points[..., 1])
        z = points[..., 2]
        gel = (r > INNER_MM) & (r < OUTER_MM) & (z > -LENGTH_MM) & (z < 0.0)
        return np.where(gel, GEL_SIGNAL, WATER_SIGNAL)

    return render_stack(
        signal, shape, SPACING_MM, first, SUBSAMPLES, PSF_SD_VOXELS, 0.0, NOISE_SD, rng
    )


def threshold_fraction(seed: int) -> float:
    low, high = THRESHOLD_FRACTIONS
    return float(np.random.default_rng([seed, 32]).uniform(low, high))


def segmented_walls(seed: int, folder: Path, fraction: float | None = None) -> SegmentedWalls:
    """Image and segment the tube for the case of ``seed``, at threshold ``fraction`` (default:
    the seed's :func:`threshold_fraction`); the stack is written to ``folder``/mri/tube.nii.gz, as a
    user's data would be."""
    path = write_nifti(tube_stack(seed), Path(folder) / "mri" / "tube.nii.gz")
    fraction = threshold_fraction(seed) if fraction is None else fraction
    params = SegmentationParams(
        gaussian_sigma_mm=GAUSSIAN_SIGMA_MM,
        bias_correction=False,
        threshold=WATER_SIGNAL + fraction * (GEL_SIGNAL - WATER_SIGNAL),
        expected_cavities=1,
    )
    return SegmentedWalls.of(segment(path, params))


def segmented_tube(
    seed: int, folder: Path, stage_mesh: MeshTet2, refined_mesh: MeshTet2
) -> SegmentedTube:
    """The stage's tube meshes fitted to the case's own segmented walls
    (:func:`segmented_walls`, module docstring)."""
    walls = segmented_walls(seed, folder)
    return SegmentedTube(
        walls.fitted(stage_mesh), walls.fitted(refined_mesh), walls_error(walls, seed)
    )


def walls_error(walls: SegmentedWalls, seed: int) -> dict[str, float]:
    """The case's threshold fraction and its segmentation's mean bore and outside radius errors
    (mm) and relative volume error, from the wall radii on 720 angles at 19 heights."""
    angles = np.linspace(-np.pi, np.pi, 720, endpoint=False)
    heights = np.linspace(-LENGTH_MM, 0.0, 21)[1:-1]
    inner, outer = walls.radii_mm(np.tile(angles, heights.size), np.repeat(heights, angles.size))
    length = walls.base_z_mm - walls.apex_z_mm
    return {
        "threshold_fraction": threshold_fraction(seed),
        "inner_radius_error_mm": float(inner.mean() - INNER_MM),
        "outer_radius_error_mm": float(outer.mean() - OUTER_MM),
        "volume_error": float(
            np.mean(outer**2 - inner**2) * length / ((OUTER_MM**2 - INNER_MM**2) * LENGTH_MM) - 1.0
        ),
    }


@dataclass(frozen=True)
class SegmentedWalls:
    """The segmented tube's walls: its signed grey-level function (> 0 in the gel, zero at the
    threshold; :meth:`cardiocal.imaging.segment.Segmentation.level`) interpolated linearly between
    the voxel centres, and the slab edges of its first and last slices (the apex and base planes,
    as :func:`cardiocal.mesh.surface.body_surface` places them)."""

    level: RegularGridInterpolator
    apex_z_mm: float
    base_z_mm: float

    @classmethod
    def of(cls, segmentation) -> SegmentedWalls:
        reference = segmentation.reference
        spacing = np.asarray(reference.GetSpacing(), float)
        origin = np.asarray(reference.GetOrigin(), float)
        level = segmentation.level()
        axes = [origin[i] + spacing[i] * np.arange(level.shape[2 - i]) for i in range(3)]
        slices = np.flatnonzero(segmentation.mask.any(axis=(1, 2)))
        return cls(
            RegularGridInterpolator((axes[2], axes[1], axes[0]), level, bounds_error=False),
            float(origin[2] + spacing[2] * (slices[0] - 0.5)),
            float(origin[2] + spacing[2] * (slices[-1] + 0.5)),
        )

    def radii_mm(self, angle: np.ndarray, z_mm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Inner and outer wall radius (mm) at polar ``angle`` and height ``z_mm``: the first
        upward and the last downward zero crossing of the level along the ray, linearly
        interpolated between samples 0.05 mm apart. The level is sampled at the slices' centres
        nearest the planes wherever ``z_mm`` lies beyond them."""
        r = np.arange(0.5 * INNER_MM, OUTER_MM + 0.5 * INNER_MM, 0.05)
        z = np.clip(z_mm, self.apex_z_mm + 1.0, self.base_z_mm - 1.0)
        points = np.stack(
            [
                np.broadcast_to(z[:, None], (z.size, r.size)),
                np.sin(angle)[:, None] * r,
                np.cos(angle)[:, None] * r,
            ],
            axis=-1,
        )
        phi = self.level(points)
        inside = phi > 0
        first = np.argmax(inside, axis=1)
        last = r.size - 1 - np.argmax(inside[:, ::-1], axis=1)
        if not np.all(inside.any(axis=1)):
            raise RuntimeError("a ray from the tube's axis meets no gel")
        rows = np.arange(z.size)

        def crossing(below: np.ndarray, above: np.ndarray) -> np.ndarray:
            a, b = phi[rows, below], phi[rows, above]
            return r[below] + (r[above] - r[below]) * a / (a - b)

        return crossing(first - 1, first), crossing(last + 1, last)

    def moved(self, points_mm: np.ndarray) -> np.ndarray:
        """Points (3, n) of the exact tube moved onto the segmented walls: a point at radius r goes
        to r_i + (r - 10)/10 (r_o - r_i), with the segmented radii at its angle and height, and
        its height maps the exact planes onto the segmented ones."""
        x, y, z = points_mm
        angle = np.arctan2(y, x)
        inner, outer = self.radii_mm(angle, z)
        fraction = (np.hypot(x, y) - INNER_MM) / (OUTER_MM - INNER_MM)
        radius = inner + fraction * (outer - inner)
        height = self.apex_z_mm + (z + LENGTH_MM) / LENGTH_MM * (self.base_z_mm - self.apex_z_mm)
        return np.stack([radius * np.cos(angle), radius * np.sin(angle), height])

    def fitted(self, mesh: MeshTet2) -> MeshTet2:
        """``mesh`` (the tube of tests/phantom/conftest.py) with every node :meth:`moved`;
        boundary names kept."""
        return dataclasses.replace(mesh, doflocs=self.moved(mesh.doflocs))


def mesh_volume_mm3(mesh: MeshTet2) -> float:
    """The mesh's volume by quadrature of det(dx/dxi) over its curved elements."""
    from skfem import Basis, ElementTetP0, Functional

    basis = Basis(mesh, ElementTetP0())
    return float(Functional(lambda w: 1.0 + 0.0 * w.x[0]).assemble(basis))
