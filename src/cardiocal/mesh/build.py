"""Segmentation -> surface -> tetra10 mesh -> tags: the mesh stage as one call."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import SimpleITK as sitk

from cardiocal.errors import ConvergenceError
from cardiocal.mesh.store import PhantomMesh
from cardiocal.mesh.surface import body_surface
from cardiocal.mesh.tetra import MeshSize, tetrahedralize


@dataclass(frozen=True)
class MeshSettings:
    """Surface extraction and mesh size (config ``mesh.surface`` and one of ``mesh.presets``)."""

    element_size_mm: float = 6.0
    surface_grid_mm: float = 1.5
    surface_sigma_mm: float = 0.0
    feature_angle_deg: float = 60.0
    max_volume_change: float = 0.005
    min_jacobian_ratio: float = 0.2


def build_mesh(
    level: np.ndarray,
    reference: sitk.Image,
    settings: MeshSettings,
    source: str = "segmentation",
    threads: int = 1,
) -> PhantomMesh:
    """Tagged 10-node mesh of the body ``level > 0`` (see cardiocal.mesh.surface, .tetra, .tags).

    The re-meshed volume must stay within ``max_volume_change`` of the extracted surface's: an
    element size above the thinnest feature (the tip of the RV cavity) lets the re-mesher bridge
    it, which this check turns into an error instead of a silently wrong mesh.
    """
    surface = body_surface(
        level, reference, settings.surface_sigma_mm, settings.surface_grid_mm, source
    )
    mesh = tetrahedralize(
        surface,
        MeshSize(settings.element_size_mm, settings.feature_angle_deg, settings.min_jacobian_ratio),
        threads,
    )
    tagged = PhantomMesh.tagged(mesh, surface.base_z_mm, surface.apex_z_mm, source)
    expected, got = surface.enclosed_volume_ml(), tagged.volumes_ml()["solid"]
    if abs(got / expected - 1.0) > settings.max_volume_change:
        raise ConvergenceError(
            f"mesh volume {got:.2f} mL differs from the surface's "
            f"{expected:.2f} mL by more than {100 * settings.max_volume_change:.1f} "
            f"%: element_size_mm {settings.element_size_mm} is too coarse for the geometry"
        )
    return tagged
