"""Rendering an object into a magnitude MRI stack as a scanner would, and NIfTI input/output.

Image formation, per voxel (standard magnitude-image model, e.g. Gudbjartsson & Patz 1995,
Magn. Reson. Med. 34:910):

    s(x)  = integral over the voxel (box slice profile) of the object's signal density
    s'    = PSF * s                                      (in-plane Gaussian point-spread function)
    m     = | b(x) s' + n_re + i n_im |,  n ~ N(0, noise_sd^2)   (Rician magnitude noise)

with ``b`` a smooth multiplicative receive-coil inhomogeneity. The voxel integral is a midpoint
rule on ``subsamples`` points per axis, which is the partial-volume effect.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

import numpy as np
import SimpleITK as sitk
from scipy import ndimage


def render_stack(
    signal: Callable[[np.ndarray], np.ndarray],
    shape_xyz: tuple[int, int, int],
    spacing_mm: tuple[float, float, float],
    first_voxel_centre_mm: tuple[float, float, float],
    subsamples: tuple[int, int, int],
    psf_sd_voxels: float,
    bias_amplitude: float,
    noise_sd: float,
    rng: np.random.Generator,
) -> sitk.Image:
    """Magnitude image (uint16, axes x, y, z; identity direction) of a signal density.

    ``signal(points)`` gives the noise-free signal at points (..., 3) in mm. The bias field is
    ``exp(a (0.7 u + 0.5 (v^2 - 1/3) + 0.4 u w))`` with u, v, w the coordinates scaled to [-1, 1]
    over the field of view (a smooth, mostly left-right coil sensitivity falling off with depth).
    """
    nx, ny, nz = shape_xyz
    spacing = np.asarray(spacing_mm, float)
    origin = np.asarray(first_voxel_centre_mm, float)
    xs = origin[0] + spacing[0] * np.arange(nx)
    ys = origin[1] + spacing[1] * np.arange(ny)
    zs = origin[2] + spacing[2] * np.arange(nz)
    offsets = np.stack(
        np.meshgrid(
            *[
                ((np.arange(n) + 0.5) / n - 0.5) * h
                for n, h in zip(subsamples, spacing, strict=True)
            ],
            indexing="ij",
        ),
        axis=-1,
    ).reshape(-1, 3)
    y2, x2 = np.meshgrid(ys, xs, indexing="ij")
    clean = np.zeros((nz, ny, nx))
    for k, z in enumerate(zs):
        centres = np.stack([x2, y2, np.full_like(x2, z)], axis=-1)
        for offset in offsets:
            clean[k] += signal(centres + offset)
        clean[k] /= len(offsets)
    clean = ndimage.gaussian_filter(
        clean, sigma=(0.0, psf_sd_voxels, psf_sd_voxels), mode="nearest"
    )

    def unit(values: np.ndarray) -> np.ndarray:
        return 2.0 * (values - values[0]) / (values[-1] - values[0]) - 1.0

    w, v, u = np.meshgrid(unit(zs), unit(ys), unit(xs), indexing="ij")
    bias = np.exp(bias_amplitude * (0.7 * u + 0.5 * (v**2 - 1.0 / 3.0) + 0.4 * u * w))
    real = bias * clean + rng.normal(0.0, noise_sd, clean.shape)
    imag = rng.normal(0.0, noise_sd, clean.shape)
    magnitude = np.hypot(real, imag)
    image = sitk.GetImageFromArray(
        np.clip(np.rint(magnitude), 0, np.iinfo(np.uint16).max).astype(np.uint16)
    )
    image.SetSpacing(tuple(float(h) for h in spacing))
    image.SetOrigin(tuple(float(o) for o in origin))
    image.SetDirection((1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0))
    return image


def write_nifti(image: sitk.Image, path: str | Path) -> Path:
    """Write ``image`` as (compressed) NIfTI atomically: a temporary file beside it, then rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    suffix = "".join(path.suffixes[-2:]) if path.name.endswith(".nii.gz") else path.suffix
    tmp = path.with_name(f".tmp-{os.getpid()}-{path.name[: -len(suffix)]}{suffix}")
    try:
        sitk.WriteImage(image, str(tmp), useCompression=True)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path
