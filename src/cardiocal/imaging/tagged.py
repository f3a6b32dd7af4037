"""Tagged-MRI synthesis for a 2D slice: a SPAMM tag grid written in material coordinates.

At the reference time the tag pattern is written into the tissue magnetisation; afterwards it
moves with the tissue (the defining property of tagging) and fades with T1 relaxation. A pixel at
spatial position x shows the tissue point X = phi^{-1}(x, t):

    I(x, t) = rho(X) * [1 - d(t) * (1 - T(X))] + background,       d(t) = exp(-t / T1),
    T(X)    = cos^2(pi X_1 / s) * cos^2(pi X_2 / s)                  (SPAMM 1-1 grid, spacing s),

where rho is the tissue (proton-density) weight, 1 inside the hydrogel; water gives a flat
background. Each pixel is the mean of ``supersample^2`` sub-samples (partial-volume blurring), and
the magnitude image carries Rician noise |I + n_re + i n_im| with n ~ N(0, sigma^2).
The inverse map is found by the fixed-point iteration X <- x - u(X), which converges when
|grad u| < 1.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline, LinearNDInterpolator, NearestNDInterpolator

#: maps reference points (n, 2) in mm to their displacement (n, 2) in mm at one time
DisplacementField = Callable[[np.ndarray], np.ndarray]


def displacement_in_time(
    time_s: np.ndarray, reference_mm: np.ndarray, displacement_mm: np.ndarray
) -> Callable[[float], DisplacementField]:
    """u(X, t) in a slice from samples: ``displacement_mm`` (times, n, 2) at in-plane reference
    points ``reference_mm`` (n, 2) at ``time_s``, a cubic spline in time and piecewise linear over
    the points (their Delaunay triangulation), the nearest sample's value outside them."""
    in_time = CubicSpline(time_s, displacement_mm, axis=0)

    def at(time: float) -> DisplacementField:
        values = in_time(time)
        linear = LinearNDInterpolator(reference_mm, values)
        nearest = NearestNDInterpolator(reference_mm, values)

        def field(points: np.ndarray) -> np.ndarray:
            out = linear(points)
            missing = ~np.isfinite(out[:, 0])
            out[missing] = nearest(points[missing])
            return out

        return field

    return at


@dataclass(frozen=True)
class SliceGrid:
    """Pixel grid of a 2D slice: ``shape`` (rows, cols), ``spacing_mm`` (row, col), ``origin_mm``
    = in-plane coordinates (c1, c2) of pixel (0, 0); columns run along c1, rows along c2."""

    shape: tuple[int, int]
    spacing_mm: tuple[float, float]
    origin_mm: tuple[float, float]

    def pixel_centres_mm(self, supersample: int = 1) -> np.ndarray:
        """In-plane coordinates (rows*s, cols*s, 2) of pixel (sub-)centres."""
        rows, cols = self.shape
        offsets = (np.arange(supersample) + 0.5) / supersample - 0.5
        c1 = (
            self.origin_mm[0]
            + (np.arange(cols)[:, None] + offsets[None, :]).ravel() * self.spacing_mm[1]
        )
        c2 = (
            self.origin_mm[1]
            + (np.arange(rows)[:, None] + offsets[None, :]).ravel() * self.spacing_mm[0]
        )
        grid_c1, grid_c2 = np.meshgrid(c1, c2)
        return np.stack([grid_c1, grid_c2], axis=-1)


@dataclass(frozen=True)
class TagSettings:
    tag_spacing_mm: float = 6.0
    t1_s: float = 0.8
    tissue_intensity: float = 1.0
    background_intensity: float = 0.12
    noise_sd: float = 0.02
    supersample: int = 3


def inverse_map(
    points_mm: np.ndarray, displacement: DisplacementField, iterations: int = 40
) -> np.ndarray:
    """Reference positions X with X + u(X) = x for spatial points x (fixed-point iteration)."""
    reference = points_mm.copy()
    for _ in range(iterations):
        reference = points_mm - displacement(reference)
    return reference


def tag_pattern(reference_mm: np.ndarray, spacing_mm: float) -> np.ndarray:
    """SPAMM 1-1 grid T(X) in [0, 1] (module docstring)."""
    return (
        np.cos(np.pi * reference_mm[..., 0] / spacing_mm) ** 2
        * np.cos(np.pi * reference_mm[..., 1] / spacing_mm) ** 2
    )


def render_tagged_frame(
    grid: SliceGrid,
    time_s: float,
    displacement: DisplacementField,
    tissue_mask: Callable[[np.ndarray], np.ndarray],
    settings: TagSettings,
    rng: np.random.Generator,
) -> np.ndarray:
    """One magnitude image (rows, cols) of the slice at ``time_s`` (module docstring)."""
    spatial = grid.pixel_centres_mm(settings.supersample)
    flat = spatial.reshape(-1, 2)
    reference = inverse_map(flat, displacement)
    tissue = tissue_mask(reference).astype(float)
    depth = np.exp(-time_s / settings.t1_s)
    modulation = 1.0 - depth * (1.0 - tag_pattern(reference, settings.tag_spacing_mm))
    intensity = (
        tissue * settings.tissue_intensity * modulation
        + (1 - tissue) * settings.background_intensity
    )
    rows, cols = grid.shape
    s = settings.supersample
    image = intensity.reshape(rows, s, cols, s).mean(axis=(1, 3))
    real = image + rng.normal(0.0, settings.noise_sd, image.shape)
    imaginary = rng.normal(0.0, settings.noise_sd, image.shape)
    return np.hypot(real, imaginary)
