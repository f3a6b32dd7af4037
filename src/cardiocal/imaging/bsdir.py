"""The BSDIR strain stage (Zhu 2014, section 5.2, Fig 9): a tagged long-axis series registered
frame-to-reference, Green strain in cylindrical components (Err, Ezz, Erz), sector means, and the
same sector means of the FE Green strain, sampled at the same reference pixels."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline

from cardiocal.errors import InputError
from cardiocal.imaging.registration import BsdirSettings, register_series
from cardiocal.imaging.strain import green_strain_2d, long_axis_cylindrical, sector_mean
from cardiocal.imaging.tagged_io import TaggedSeries

COMPONENTS = ("Err", "Ezz", "Erz")


@dataclass
class BsdirResult:
    time_s: np.ndarray
    displacement_mm: np.ndarray  # (frames, rows, cols, 2)
    sector_strain: dict[str, dict[str, np.ndarray]]  # sector -> component -> (frames,)


def bsdir_strain(
    series: TaggedSeries,
    sectors: dict[str, np.ndarray],
    settings: BsdirSettings,
    progress: bool = False,
) -> BsdirResult:
    """Register the series, compute E in the slice, average each component over each sector."""
    displacement = register_series(series.frames, series.grid, settings, progress)
    strain = long_axis_cylindrical(green_strain_2d(displacement, series.grid), series.grid)
    means = {
        name: {c: sector_mean(strain[c], mask) for c in COMPONENTS}
        for name, mask in sectors.items()
    }
    return BsdirResult(series.frame_time_s, displacement, means)


def sector_reference_points(series: TaggedSeries, mask: np.ndarray) -> np.ndarray:
    """Phantom coordinates (3, n) of the reference pixel centres of a sector."""
    return series.phantom_points_mm(series.grid.pixel_centres_mm()[mask])


#: least share of a sector's pixel centres that must lie in the FE mesh: the partial-volume pixels
#: at the wall's edge may fall outside, but a sector mostly outside the mesh (another slice, another
#: geometry) would compare the images' mean with that of a few edge pixels
MIN_INSIDE_FRACTION = 0.5


def check_frame_times(series: TaggedSeries, simulated_time_s: np.ndarray) -> None:
    """Every frame time lies in the simulated cycle ``simulated_time_s`` (half a solver step of
    slack at either end); otherwise one line naming the series file and ``frame_time_s`` (times
    written in ms, or a series of another case, are refused rather than clipped to the cycle)."""
    times = np.asarray(simulated_time_s, dtype=float)
    start, end = float(times[0]), float(times[-1])
    slack = 0.5 * float(np.min(np.diff(times))) if times.size > 1 else 0.0
    outside = (series.frame_time_s < start - slack) | (series.frame_time_s > end + slack)
    if np.any(outside):
        first = float(series.frame_time_s[np.flatnonzero(outside)[0]])
        raise InputError(
            series.path,
            "frame_time_s",
            f"frame time {first:g} s outside the simulated "
            f"cycle {start:g}-{end:g} s (times in ms?)",
        )


def fe_sector_strain(
    solution, series: TaggedSeries, sectors: dict[str, np.ndarray], sectors_path: str | None = None
) -> dict[str, dict[str, np.ndarray]]:
    """Sector means of the FE Green strain (cylindrical about the long axis z through the origin)
    at the series' frame times (cubic spline over the solver steps). Points outside the mesh
    (partial-volume pixels at the wall's edge) are left out; a sector with less than
    :data:`MIN_INSIDE_FRACTION` of its pixel centres in the mesh is refused, naming the sectors
    file ``sectors_path`` and the sector."""
    from cardiocal.phantom.sampling import locate_inside

    check_frame_times(series, solution.times)
    out = {}
    for name, mask in sectors.items():
        points = sector_reference_points(series, mask)
        kept, location = locate_inside(solution, points)
        if kept.sum() < MIN_INSIDE_FRACTION * kept.size:
            raise InputError(
                sectors_path,
                f"sectors.{name}.polygon_mm",
                f"only {kept.sum()} of its {kept.size} pixel centres lie in the FE mesh (at "
                f"least {MIN_INSIDE_FRACTION:.0%}): a sector of another slice or geometry?",
            )
        per_step, _ = sector_strain_at_steps(solution, points[:, kept], location)
        at_frames = CubicSpline(solution.times, per_step, axis=0)(
            np.clip(series.frame_time_s, solution.times[0], solution.times[-1])
        )
        out[name] = {c: at_frames[:, i] for i, c in enumerate(COMPONENTS)}
    return out


def _cylindrical_means(tensors: np.ndarray, points_mm: np.ndarray) -> np.ndarray:
    """(..., 3): the means over the points of the cylindrical rr, zz and rz components of
    tensors (..., n, 3, 3) at reference points (3, n), about the long axis z through the origin."""
    from cardiocal.fe import cylindrical_components

    cyl = cylindrical_components(tensors, points_mm, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0))
    return np.stack(
        [cyl[..., 0, 0].mean(axis=-1), cyl[..., 2, 2].mean(axis=-1), cyl[..., 0, 2].mean(axis=-1)],
        axis=-1,
    )


def sector_strain_at_steps(
    solution,
    points_mm: np.ndarray,
    location: tuple[np.ndarray, np.ndarray],
    slope_mm: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray | None]:
    """The FE sector means of Err, Ezz, Erz (n_steps, 3; :data:`COMPONENTS`) at every solver step
    of ``solution``, over reference points (3, n) in the mesh (``location`` from
    :func:`cardiocal.phantom.sampling.locate_inside`), and, given a nodal displacement sensitivity
    ``slope_mm`` = du/dtheta (n_steps, n_nodes, 3), their derivative in theta (n_steps, 3).

    With F = I + grad u, E = (F^T F - I) / 2 is quadratic in u, so its derivative along du is exact:

        dE/dtheta = (dF^T F + F^T dF) / 2,   dF = grad(du/dtheta),

    and the cylindrical components and the sector mean are linear in E.
    """
    from cardiocal.fe.kinematics import EYE, green_lagrange
    from cardiocal.fe.post import interpolate_p2

    _, grad = interpolate_p2(solution.space, np.asarray(solution.displacement_mm), location)
    assert grad is not None
    F = EYE + grad
    strain = _cylindrical_means(green_lagrange(F), points_mm)
    if slope_mm is None:
        return strain, None
    _, d_grad = interpolate_p2(solution.space, np.asarray(slope_mm, dtype=float), location)
    assert d_grad is not None
    half = 0.5 * np.einsum("...kI,...kJ->...IJ", d_grad, F)
    return strain, _cylindrical_means(half + np.swapaxes(half, -1, -2), points_mm)


def compare_sector_strains(
    bsdir: dict[str, dict[str, np.ndarray]], fe: dict[str, dict[str, np.ndarray]]
) -> dict:
    """RMSE per sector and component, and the peak (largest |value|) strain of both methods."""
    rmse: dict[str, dict[str, float]]
    peaks: dict[str, dict[str, dict[str, float]]]
    rmse, peaks = {}, {}
    for sector in bsdir:
        rmse[sector], peaks[sector] = {}, {}
        for c in COMPONENTS:
            a, b = bsdir[sector][c], fe[sector][c]
            rmse[sector][c] = float(np.sqrt(np.mean((a - b) ** 2)))
            peaks[sector][c] = {
                "bsdir": float(a[np.argmax(np.abs(a))]),
                "fe": float(b[np.argmax(np.abs(b))]),
            }
    return {"rmse": rmse, "peak_strain": peaks}
