"""B-spline deformable image registration (BSDIR; Rueckert et al. 1999, Zhu 2014 section 5.2).

Each frame is registered to the reference frame (t = 0) with SimpleITK's cubic B-spline
free-form deformation, multi-resolution, warm-started from the previous frame's transform. The
registration finds T with  moving(T(X)) ~ fixed(X), so T maps a reference (material) point X to
its position in the frame: the Lagrangian displacement is u(X) = T(X) - X on the reference grid.
The regularisation is that of the B-spline itself: the control-point spacing (mm) and the
Gaussian smoothing of the multi-resolution pyramid.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import SimpleITK as sitk

from cardiocal.imaging.tagged import SliceGrid

METRICS = {
    "correlation": lambda method: method.SetMetricAsCorrelation(),
    "mean_squares": lambda method: method.SetMetricAsMeanSquares(),
    "mattes": lambda method: method.SetMetricAsMattesMutualInformation(numberOfHistogramBins=32),
}


@dataclass(frozen=True)
class BsdirSettings:
    grid_spacing_mm: float = 12.0
    metric: str = "correlation"
    iterations: int = 200
    shrink_factors: tuple[int, ...] = (2, 1)
    smoothing_sigmas_mm: tuple[float, ...] = (2.0, 0.0)
    gradient_tolerance: float = 1e-6


def to_sitk(image: np.ndarray, grid: SliceGrid) -> sitk.Image:
    """A 2D SimpleITK image with spacing (col, row) and origin at the pixel-(0, 0) centre, in mm."""
    itk = sitk.GetImageFromArray(np.asarray(image, dtype=np.float64))
    itk.SetSpacing((grid.spacing_mm[1], grid.spacing_mm[0]))
    itk.SetOrigin(tuple(grid.origin_mm))
    return itk


def register_frame(fixed: sitk.Image, moving: sitk.Image, settings: BsdirSettings, initial: sitk.BSplineTransform | None = None) -> sitk.BSplineTransform:
    """B-spline transform T with moving(T(X)) ~ fixed(X)."""
    if initial is None:
        extent_mm = [size * spacing for size, spacing in zip(fixed.GetSize(), fixed.GetSpacing())]
        mesh_size = [max(1, int(round(extent / settings.grid_spacing_mm))) for extent in extent_mm]
        initial = sitk.BSplineTransformInitializer(fixed, mesh_size, 3)
    transform = sitk.BSplineTransform(initial)
    method = sitk.ImageRegistrationMethod()
    METRICS[settings.metric](method)
    method.SetInterpolator(sitk.sitkLinear)
    method.SetOptimizerAsLBFGSB(gradientConvergenceTolerance=settings.gradient_tolerance, numberOfIterations=settings.iterations, maximumNumberOfCorrections=7)
    method.SetShrinkFactorsPerLevel(list(settings.shrink_factors))
    method.SetSmoothingSigmasPerLevel(list(settings.smoothing_sigmas_mm))
    method.SmoothingSigmasAreSpecifiedInPhysicalUnitsOn()
    method.SetInitialTransform(transform, inPlace=True)
    method.Execute(fixed, moving)
    return transform


def displacement_on_grid(transform: sitk.Transform, grid: SliceGrid) -> np.ndarray:
    """u(X) = T(X) - X (rows, cols, 2) in mm at the reference pixel centres; components (c1, c2)."""
    field = sitk.TransformToDisplacementField(
        transform,
        sitk.sitkVectorFloat64,
        (grid.shape[1], grid.shape[0]),
        tuple(grid.origin_mm),
        (grid.spacing_mm[1], grid.spacing_mm[0]),
    )
    return sitk.GetArrayFromImage(field)


def register_series(frames: np.ndarray, grid: SliceGrid, settings: BsdirSettings, progress: bool = False) -> np.ndarray:
    """Displacement (frames, rows, cols, 2) in mm of every frame against frame 0 (frame 0: zero)."""
    from tqdm import tqdm

    fixed = to_sitk(frames[0], grid)
    displacements = np.zeros(frames.shape + (2,))
    transform = None
    for index in tqdm(range(1, frames.shape[0]), desc="BSDIR", disable=not progress):
        transform = register_frame(fixed, to_sitk(frames[index], grid), settings, transform)
        displacements[index] = displacement_on_grid(transform, grid)
    return displacements
