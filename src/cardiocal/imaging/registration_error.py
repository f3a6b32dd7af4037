"""The registration's own error in the sector strains, estimated on the model's motion.

BSDIR's sector strains carry an error of their own (the control grid's regularisation, the tags'
fading, the noise; ``docs/strain.md``). Its size and shape depend on the motion, the tags and the
images, and it is not white: it moves a series' frames together. To state it, the model's own
motion is imaged and registered as the data were:

1. the FE run's in-plane displacement at the reference pixel centres of the slice that lie in the
   mesh, u(X, t), a cubic spline over the solver steps and piecewise linear between the pixels
   (:func:`cardiocal.imaging.tagged.displacement_in_time`);
2. a SPAMM-tagged series of that motion at the series' frame times, on the series' grid
   (:func:`cardiocal.imaging.tagged.render_tagged_frame`): the tissue is the mesh's section of the
   slice, the tag spacing and T1 are the protocol's (config), the tissue and background intensity
   and the noise SD are measured on the series itself (:func:`measured_intensities`);
3. that series registered with the workflow's BSDIR settings; its sector strains minus the FE's
   own at the same pixels (:func:`cardiocal.imaging.bsdir.fe_sector_strain`) are one draw of the
   registration's error e_k(t) on a motion like the data's;
4. steps 2-3 for ``draws`` noise draws k = 0, ..., K - 1.

The error is mostly the noise's, not the motion's: on the shipped phantom one draw's sector errors
have the size of the actual registration error but not its shape (``docs/strain.md``). So the
draws are used as a sample of a random error, not as a shape. A few draws' second moment spans only
their few directions, so each series' error is given a covariance of its own form instead
(:func:`covariance_roots`), a Gaussian process over the frames (Kennedy and O'Hagan 2001, J. R.
Stat. Soc. B 63:425, their discrepancy term) with its hyperparameters estimated from the draws:

    C_ij = a_i a_j rho^|i - j|,

a_i^2 the draws' mean square at frame i (over three neighbouring frames), rho their lag-one
correlation once divided by a (pooled over the draws). The stage adds C to the series' noise
(``cardiocal.discrepancy.residuals.LowRankModelError`` with the columns of C's square root). It is
the error of this image model: a scanner's tag profile, field inhomogeneity or through-plane
motion are not in it.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy import ndimage
from scipy.interpolate import RegularGridInterpolator

from cardiocal.imaging.bsdir import COMPONENTS, bsdir_strain, fe_sector_strain
from cardiocal.imaging.registration import BsdirSettings
from cardiocal.imaging.tagged import TagSettings, displacement_in_time, render_tagged_frame
from cardiocal.imaging.tagged_io import TaggedSeries

#: the mean of the SPAMM 1-1 pattern cos^2(pi X1 / s) cos^2(pi X2 / s) over a tag period
MEAN_TAG_PATTERN = 0.25


@dataclass(frozen=True)
class RegistrationErrorSettings:
    """Config ``strain.registration_error``: whether to estimate it, the protocol's tag spacing
    (mm) and the gel's T1 (s), the sub-pixel samples of the rendering, the noise draws and their
    seed."""

    estimate: bool = False
    tag_spacing_mm: float = 6.0
    t1_s: float = 0.8
    supersample: int = 3
    draws: int = 4
    seed: int = 0

    @classmethod
    def from_config(cls, section: dict) -> RegistrationErrorSettings:
        return cls(**section)


def model_slice_motion(solution, series: TaggedSeries):
    """The FE run's in-plane displacement u(X, t) (mm) over the slice's reference pixel centres
    that lie in the mesh (module docstring, step 1), and their mask (rows, cols)."""
    from cardiocal.fe.post import interpolate_p2
    from cardiocal.phantom.sampling import locate_inside

    centres = series.grid.pixel_centres_mm().reshape(-1, 2)
    inside, location = locate_inside(solution, series.phantom_points_mm(centres))
    nodal = np.asarray(solution.displacement_mm, dtype=float)
    values, _ = interpolate_p2(solution.space, nodal, location, gradient=False)
    in_plane = values @ np.asarray(series.slice_axes, dtype=float).T  # (steps, n, 2)
    field = displacement_in_time(np.asarray(solution.times), centres[inside], in_plane)
    return field, inside.reshape(series.grid.shape)


def model_tissue(solution, series: TaggedSeries, pixels_in_mesh: np.ndarray, supersample: int):
    """The mesh's section of the slice as a function of in-plane reference points (n, 2): the
    mesh located once on the ``supersample`` x ``supersample`` sub-centres of the pixels within a
    pixel of those whose centre is in the mesh (``pixels_in_mesh``), then the nearest
    sub-centre's answer (none elsewhere)."""
    from cardiocal.phantom.sampling import locate_inside

    s = supersample
    fine = series.grid.pixel_centres_mm(s)  # (rows s, cols s, 2)
    near = np.repeat(np.repeat(ndimage.binary_dilation(pixels_in_mesh), s, 0), s, 1)
    inside = np.zeros(fine.shape[:2], dtype=bool)
    inside[near] = locate_inside(solution, series.phantom_points_mm(fine[near]))[0]
    raster = RegularGridInterpolator(
        (fine[:, 0, 1], fine[0, :, 0]),
        inside.astype(float),
        method="nearest",
        bounds_error=False,
        fill_value=0.0,
    )
    return lambda points: raster(points[:, ::-1]) > 0.5


def measured_intensities(
    series: TaggedSeries, tissue_pixels: np.ndarray, t1_s: float
) -> tuple[float, float, float]:
    """Tissue and background intensity and noise SD of the series' images: the background the
    median of frame 0 at least two pixels off the tissue, the noise SD the frame-to-frame change
    there, 1.4826 times its median absolute deviation over sqrt 2 (static water; the tissue
    moving in is an outlier), and the tissue intensity rho the least-squares fit of
    the mean over the tissue one pixel in from its edge to rho (1 - d(t) (1 - 1/4)),
    d(t) = exp(-t / T1) (the SPAMM pattern's mean over a period is 1/4)."""
    frames = np.asarray(series.frames, dtype=float)
    water = ~ndimage.binary_dilation(tissue_pixels, iterations=2)
    background = float(np.median(frames[0][water]))
    change = np.diff(frames[:, water], axis=0)
    noise_sd = float(1.4826 * np.median(np.abs(change - np.median(change))) / np.sqrt(2.0))
    core = ndimage.binary_erosion(tissue_pixels)
    mean = frames[:, core].mean(axis=1)
    model = 1.0 - np.exp(-series.frame_time_s / t1_s) * (1.0 - MEAN_TAG_PATTERN)
    tissue = float(mean @ model / (model @ model))
    return tissue, background, noise_sd


def registration_error(
    solution,
    series: TaggedSeries,
    sectors: dict[str, np.ndarray],
    bsdir: BsdirSettings,
    settings: RegistrationErrorSettings,
    sectors_path: str | None = None,
    progress=None,
    fe: dict[str, dict[str, np.ndarray]] | None = None,
) -> list[dict[str, dict[str, np.ndarray]]]:
    """The registration's error in each sector and component at the series' frames, one dict a
    noise draw (module docstring): BSDIR's sector strain of the model's own motion imaged like the
    series, minus the FE's sector strain (``fe``, when the caller has it:
    :func:`cardiocal.imaging.bsdir.fe_sector_strain` of the same solution). ``progress(k)`` is
    called before draw k."""
    field_at, pixels_in_mesh = model_slice_motion(solution, series)
    tissue = model_tissue(solution, series, pixels_in_mesh, settings.supersample)
    tissue_intensity, background, noise_sd = measured_intensities(
        series, pixels_in_mesh, settings.t1_s
    )
    tags = TagSettings(
        tag_spacing_mm=settings.tag_spacing_mm,
        t1_s=settings.t1_s,
        tissue_intensity=tissue_intensity,
        background_intensity=background,
        noise_sd=noise_sd,
        supersample=settings.supersample,
    )
    if fe is None:
        fe = fe_sector_strain(solution, series, sectors, sectors_path)
    fields = [field_at(float(t)) for t in series.frame_time_s]
    draws = []
    for k in range(settings.draws):
        if progress is not None:
            progress(k)
        rng = np.random.default_rng([settings.seed, k])
        frames = np.stack(
            [
                render_tagged_frame(series.grid, float(t), field, tissue, tags, rng)
                for t, field in zip(series.frame_time_s, fields, strict=True)
            ]
        ).astype(np.float32)
        imaged = bsdir_strain(replace(series, frames=frames), sectors, bsdir).sector_strain
        draws.append(
            {name: {c: imaged[name][c] - fe[name][c] for c in COMPONENTS} for name in sectors}
        )
    return draws


def covariance_roots(draws: np.ndarray) -> np.ndarray:
    """Square-root columns (n, n) of one series' covariance C (module docstring) from its draws
    (K, n) at the frames: C = R R^T."""
    draws = np.asarray(draws, dtype=float)
    square = np.mean(draws**2, axis=0)
    padded = np.concatenate([square[:1], square, square[-1:]])
    size = np.sqrt(np.convolve(padded, np.ones(3) / 3.0, mode="valid"))
    size[square == 0.0] = 0.0  # the reference frame: no error by construction
    scaled = np.divide(draws, size, out=np.zeros_like(draws), where=size > 0)
    rho = float(
        np.clip(np.sum(scaled[:, 1:] * scaled[:, :-1]) / max(np.sum(scaled**2), 1e-300), 0.0, 0.999)
    )
    lags = np.abs(np.subtract.outer(np.arange(draws.shape[1]), np.arange(draws.shape[1])))
    covariance = np.outer(size, size) * rho**lags
    values, vectors = np.linalg.eigh(covariance)
    return vectors * np.sqrt(np.clip(values, 0.0, None))
