"""B-spline deformable image registration (BSDIR; Rueckert et al. 1999, Zhu 2014 section 5.2).

Each frame is registered to the reference frame (t = 0) with SimpleITK's cubic B-spline
free-form deformation, multi-resolution, warm-started from the previous frame's transform. The
registration finds T with  moving(T(X)) ~ fixed(X), so T maps a reference (material) point X to
its position in the frame: the Lagrangian displacement is u(X) = T(X) - X on the reference grid.
The regularisation is that of the B-spline itself: the control-point spacing (mm) and the
Gaussian smoothing of the multi-resolution pyramid.

Metric. The tags fade (T1): inside the tissue a frame shows I = (1 - d) + d T(X) with
d = exp(-t / T1), while the water keeps its intensity. The fixed-to-moving intensity relation is
therefore not one linear map (it maps the tags with slope d and offset 1 - d, the water with
slope 1), so the normalised correlation metric cannot match the tags and the wall's edges at once:
on the phantom's series it widens the wall to trade edge misfit for tag misfit, which appears as a
spurious radial strain E_rr = +0.13 to +0.16 at t = 0.9 s on a *static* wall and turned the
truth's E_rr = -0.066 at 0.4 s into +0.07 (``tests/imaging/test_bsdir_truth.py``). Mattes mutual
information (Mattes et al. 2003) assumes only a statistical dependence between the intensities and
is the metric against frame 0; the workflow registers against references faded like each frame
under mean squares instead (fading model, below). Linear interpolation of the moving image biases
sub-pixel registration (its metric is not smooth between pixel centres); the cubic B-spline
interpolator reduced the RMSE of the sector E_rr against the truth on the phantom's series from
0.054 and 0.028 to 0.018 and 0.012 (under Mattes). Optimizer:
gradient descent with a line search and parameter scales from the physical shift of the control
points; L-BFGS-B under Mattes lost a 5 degree rotation at full resolution (it stopped on a spurious
optimum with the frame unmoved).

Late in the cycle the tags have faded (d < 0.5 after 0.55 s at T1 = 0.8 s) and the wall is back
near its reference shape: the metric is flat there, and the sector E_rr of the last frames is
sensitive to round-off: with the metric multi-threaded (sums in a varying order, parameters of two
identical registrations differing by 1e-12) the sector-B E_rr of case A at 0.9 s came out +0.11 in
one run and -0.00 in another. The metric's thread count is a setting (default 1, the global ITK
default set around each registration), which makes a result reproducible, not better determined.

Convergence. Gradient descent stops when the slope of the normalised metric over its last 10
iterations falls below ``convergence_minimum`` (ITK's window convergence monitor), or after
``iterations`` a level. At 1e-6 most frames ran 100-200 iterations a level for nothing the images
determine: on the shipped series 1e-4 registers case A in 34.5 s instead of 96 s and case B in 38 s
instead of 140 s, as accurate against the truth (``benchmarks/bsdir_speed.py``, docs/strain.md).

Grid placement. Where the control points sit is arbitrary, yet a registration's result depends on
it: with the sector strains taken from a few pixels (a 7.5 mm sector is about five pixels across
the wall, so a sector E_rr error of 0.02 is a relative displacement error of 0.1 pixel), the
optimizer's path through the metric differs from one placement to the next. With
``grid_shifts`` the series is registered once a placement, the control grid moved by each given
fraction of its spacing along both image axes (the transform domain grown by one cell so that the
image stays covered), and the displacements averaged (``benchmarks/bsdir_noise_draws.py``).

Fading model. Mutual information pays for its freedom: on the phantom's series its sector E_rr
error (0.02-0.03) is several times the Cramer-Rao bound of the sector mean under the same B-spline
(about 0.008 at the series' noise), while mean squares against a reference faded like the frame
comes within that bound. SPAMM fading gives that reference from the series itself. A tissue
point shows I(X, t) = rho [1 - d(t) (1 - T(X))] + (1 - rho) b, so frame k pulled back to the
reference grid is F + (1 - d_k) (P - F), with F the reference frame (d = 1) and P the untagged
image rho + (1 - rho) b. A cardiac series ends where it began (end-diastole): its last frame L
shows the reference shape faded by d_L, so P - F = (L - F) / (1 - d_L) and frame k's reference is

    R_k = F + a_k (L - F),        a_k = (1 - d_k) / (1 - d_L) = (m_k - m_0) / (m_L - m_0),

with m_k the frame's mean intensity (tissue that keeps its area and tag mean in the slice fades
the image mean by (1 - d_k) times a constant). With ``fading = "last_frame"`` frame k is
registered to R_k (under ``metric``, mean squares by default); neither T1 nor a tissue mask is
needed. A series whose last frame is not back at the reference shape, or tissue moving through
the slice (its tag phase is not F's), breaks the model; use ``fading = "none"`` (frame 0 as the
reference of every frame, under mutual information).

Tags are periodic: a frame can only be followed if it moves less than half the tag spacing from
the previous frame's estimate (the warm start), else the registration locks onto the neighbouring
tag (``benchmarks/bsdir_accuracy.py``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, cast

import numpy as np
import SimpleITK as sitk

from cardiocal.imaging.tagged import SliceGrid

METRICS = {
    "correlation": lambda method, settings: method.SetMetricAsCorrelation(),
    "mean_squares": lambda method, settings: method.SetMetricAsMeanSquares(),
    "mattes": lambda method, settings: method.SetMetricAsMattesMutualInformation(
        numberOfHistogramBins=settings.histogram_bins
    ),
}
OPTIMIZERS = {
    "lbfgsb": lambda method, settings: method.SetOptimizerAsLBFGSB(
        gradientConvergenceTolerance=settings.gradient_tolerance,
        numberOfIterations=settings.iterations,
        maximumNumberOfCorrections=7,
    ),
    "gradient_descent": lambda method, settings: (
        method.SetOptimizerAsGradientDescentLineSearch(
            learningRate=1.0,
            numberOfIterations=settings.iterations,
            convergenceMinimumValue=settings.convergence_minimum,
            convergenceWindowSize=10,
        ),
        method.SetOptimizerScalesFromPhysicalShift(),
    ),
}
INTERPOLATORS = {"linear": sitk.sitkLinear, "bspline": sitk.sitkBSpline}


@dataclass(frozen=True)
class BsdirSettings:
    #: control-point spacing along the slice's (c1, c2) axes, or one spacing for both
    grid_spacing_mm: float | tuple[float, float] = 12.0
    metric: str = "mattes"
    iterations: int = 200
    shrink_factors: tuple[int, ...] = (2, 1)
    smoothing_sigmas_mm: tuple[float, ...] = (2.0, 0.0)
    gradient_tolerance: float = 1e-6
    optimizer: str = "gradient_descent"
    convergence_minimum: float = 1e-4
    interpolator: str = "bspline"
    histogram_bins: int = 32
    threads: int = 1
    grid_shifts: tuple[float, ...] = (0.0,)
    #: "none": frame 0 is every frame's reference; "last_frame": frame k's reference is frame 0
    #: faded like frame k, from the series' last frame (module docstring, fading model)
    fading: str = "none"

    @classmethod
    def from_config(cls, section: dict) -> BsdirSettings:
        """Settings from the config's ``strain.bsdir`` section (lists become tuples)."""
        return cls(
            **cast(
                dict[str, Any],
                {
                    key: tuple(value) if isinstance(value, list) else value
                    for key, value in section.items()
                },
            )
        )


def to_sitk(image: np.ndarray, grid: SliceGrid) -> sitk.Image:
    """A 2D SimpleITK image with spacing (col, row) and origin at the pixel-(0, 0) centre, in mm."""
    itk = sitk.GetImageFromArray(np.asarray(image, dtype=np.float64))
    itk.SetSpacing((grid.spacing_mm[1], grid.spacing_mm[0]))
    itk.SetOrigin(tuple(grid.origin_mm))
    return itk


def initial_transform(
    fixed: sitk.Image, settings: BsdirSettings, shift: float = 0.0
) -> sitk.BSplineTransform:
    """The identity B-spline transform over ``fixed`` with control points about
    ``settings.grid_spacing_mm`` apart (along c1 and c2); with ``shift`` > 0 the grid is moved by
    that fraction of its spacing along both axes and has one more cell (module docstring, grid
    placement)."""
    extent_mm = [
        size * spacing for size, spacing in zip(fixed.GetSize(), fixed.GetSpacing(), strict=True)
    ]
    mesh_size = [
        max(1, int(round(extent / grid)))
        for extent, grid in zip(
            extent_mm, np.broadcast_to(settings.grid_spacing_mm, 2), strict=True
        )
    ]
    transform = sitk.BSplineTransformInitializer(fixed, mesh_size, 3)
    if shift == 0.0:
        return transform
    cell_mm = np.asarray(transform.GetTransformDomainPhysicalDimensions()) / mesh_size
    origin_mm = np.asarray(transform.GetTransformDomainOrigin())
    transform.SetTransformDomainOrigin(tuple(origin_mm - shift * cell_mm))
    transform.SetTransformDomainPhysicalDimensions(
        tuple(np.asarray(transform.GetTransformDomainPhysicalDimensions()) + cell_mm)
    )
    transform.SetTransformDomainMeshSize([size + 1 for size in mesh_size])
    return transform


def register_frame(
    fixed: sitk.Image,
    moving: sitk.Image,
    settings: BsdirSettings,
    initial: sitk.BSplineTransform,
) -> sitk.BSplineTransform:
    """B-spline transform T with moving(T(X)) ~ fixed(X), started from a copy of ``initial`` (the
    previous frame's transform, or :func:`initial_transform`)."""
    transform = sitk.BSplineTransform(initial)
    method = sitk.ImageRegistrationMethod()
    METRICS[settings.metric](method, settings)
    method.SetInterpolator(INTERPOLATORS[settings.interpolator])
    OPTIMIZERS[settings.optimizer](method, settings)
    method.SetShrinkFactorsPerLevel(list(settings.shrink_factors))
    method.SetSmoothingSigmasPerLevel(list(settings.smoothing_sigmas_mm))
    method.SmoothingSigmasAreSpecifiedInPhysicalUnitsOn()
    method.SetInitialTransform(transform, inPlace=True)
    threads = sitk.ProcessObject.GetGlobalDefaultNumberOfThreads()
    sitk.ProcessObject.SetGlobalDefaultNumberOfThreads(settings.threads)  # the metric's threader
    try:
        method.Execute(fixed, moving)
    finally:
        sitk.ProcessObject.SetGlobalDefaultNumberOfThreads(threads)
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


def faded_references(frames: np.ndarray) -> np.ndarray:
    """R_k = F + a_k (L - F) (frames, rows, cols): the reference frame F faded like frame k, from
    the last frame L, a_k = (m_k - m_0) / (m_L - m_0) from the frames' mean intensities (module
    docstring, fading model; all a_k = 0 when the mean does not change)."""
    means = frames.reshape(len(frames), -1).mean(axis=1)
    change = means[-1] - means[0]
    if abs(change) <= 1e-9 * abs(means[0]):
        fractions = np.zeros(len(frames))
    else:
        fractions = (means - means[0]) / change
    return frames[0][None] + fractions[:, None, None] * (frames[-1] - frames[0])[None]


def register_series(
    frames: np.ndarray, grid: SliceGrid, settings: BsdirSettings, progress: bool = False
) -> np.ndarray:
    """Displacement (frames, rows, cols, 2) in mm of every frame against frame 0 (frame 0: zero),
    the mean over the control-grid placements ``settings.grid_shifts``, each a series registered
    frame by frame, warm-started from the previous frame's transform, frame k against frame 0
    (``settings.fading`` "none") or against frame 0 faded like frame k ("last_frame",
    :func:`faded_references`)."""
    from tqdm import tqdm

    fixed = to_sitk(frames[0], grid)
    if settings.fading == "last_frame":
        references = [to_sitk(reference, grid) for reference in faded_references(frames)]
    else:
        references = [fixed] * len(frames)
    displacements = np.zeros((len(settings.grid_shifts),) + frames.shape + (2,))
    steps = tqdm(
        total=len(settings.grid_shifts) * (frames.shape[0] - 1), desc="BSDIR", disable=not progress
    )
    for placement, shift in enumerate(settings.grid_shifts):
        transform = initial_transform(fixed, settings, shift)
        for index in range(1, frames.shape[0]):
            transform = register_frame(
                references[index], to_sitk(frames[index], grid), settings, transform
            )
            displacements[placement, index] = displacement_on_grid(transform, grid)
            steps.update()
    steps.close()
    return displacements.mean(axis=0)
