"""Segmentation of the phantom from its short-axis MRI stack (Zhu et al. 2014, section 2).

The paper's steps: (1) recursive Gaussian filter, sigma = 1.4 mm; (2) threshold; (3) morphological
operations that fill cavities, remove artefacts and isolated objects. The Gaussian is given per axis
(x, y, z). Measured on the digital phantom, two departures from the paper's value are the default:
no smoothing through the 2 mm slices (it mixes the water above the base plane into the top slice,
whose 4 mm RV free wall then drops below the threshold and the RV cavity opens into the tank), and
0.7 mm in-plane (a blurred edge's half-maximum moves into convex regions by about sigma^2 kappa / 2
and rounds the acute horns of the RV crescent: at the default mesh size, 1.4 mm leaves the meshed
RV cavity 3.5 % small and the LV 1.5 %, 0.7 mm 2.2 % and 0.7 %; Dice 0.993 and 0.996). What a
careful user adds:

* N4 bias-field correction (Tustison et al. 2010, IEEE TMI 29:1310) before the threshold, so that a
  smooth coil inhomogeneity does not move the hydrogel/water boundary;
* the half-maximum threshold midway between the water and hydrogel histogram peaks (Otsu's
  threshold, also available, is pulled towards the far more numerous water voxels and moves the
  boundary outwards by a fraction of a voxel: about 5 % of the wall volume here);
* a morphological opening in-plane that removes one-pixel spurs of noise;
* hole filling in 3D only: it fills what is enclosed by gel (air bubbles), while the two ventricular
  cavities, open to the water above the base plane, stay open (filling slice by slice would close
  them);
* the largest connected body is kept; isolated objects smaller than ``isolated_max_fraction`` of it
  are removed; a second body larger than that is an error (two bodies: which is the phantom?).

Images are read with SimpleITK; coordinates are ITK physical coordinates (mm), arrays are (z, y, x).
"""

from __future__ import annotations

import gzip
import struct
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import SimpleITK as sitk
from scipy import ndimage

from cardiocal.errors import InputError
from cardiocal.io import require_file

THRESHOLD_FIELD = "mesh.segmentation.threshold"


@dataclass(frozen=True)
class SegmentationParams:
    """Parameters of :func:`segment` (config section ``mesh.segmentation``)."""

    gaussian_sigma_mm: tuple[float, float, float] = (0.7, 0.7, 0.0)
    bias_correction: bool = True
    bias_shrink_factor: int = 2
    bias_iterations: tuple[int, ...] = (30, 30, 20)
    threshold: str | float = "half_maximum"
    opening_radius_px: int = 1
    isolated_max_fraction: float = 0.05
    expected_cavities: int = 2

    @classmethod
    def from_config(cls, section: dict) -> SegmentationParams:
        values = dict(section)
        if "gaussian_sigma_mm" in values:
            values["gaussian_sigma_mm"] = tuple(float(v) for v in values["gaussian_sigma_mm"])
        if "bias_iterations" in values:
            values["bias_iterations"] = tuple(int(v) for v in values["bias_iterations"])
        return cls(**values)


@dataclass
class Segmentation:
    """Binary mask of the phantom body on the image grid, and what the steps found."""

    mask: np.ndarray  # uint8 (z, y, x)
    reference: sitk.Image  # geometry (spacing, origin, direction) of the mask
    threshold: float
    smoothed: np.ndarray  # filtered (bias-corrected) intensities, float32 (z, y, x)
    contrast: float = 1.0  # median body minus median background intensity of ``smoothed``
    removed_objects_ml: list[float] = field(default_factory=list)
    filled_holes_ml: float = 0.0
    cavity_openings: int = 0

    def level(self) -> np.ndarray:
        """Signed grey-level function, > 0 in the body: (smoothed - threshold) / contrast, set to
        +-1/2 where the mask disagrees with the threshold (filled holes in, removed objects out),
        for sub-voxel surface extraction at the threshold
        (:func:`cardiocal.mesh.surface.body_surface`)."""
        phi = (self.smoothed.astype(float) - self.threshold) / self.contrast
        inside = self.mask > 0
        phi = np.where(inside & (phi <= 0), 0.5, phi)  # filled holes: gel
        return np.where(~inside & (phi > 0), -0.5, phi)  # removed objects and spurs: water

    @property
    def voxel_volume_ml(self) -> float:
        return float(np.prod(self.reference.GetSpacing())) / 1000.0

    @property
    def volume_ml(self) -> float:
        return float(self.mask.sum()) * self.voxel_volume_ml

    def image(self) -> sitk.Image:
        out = sitk.GetImageFromArray(self.mask.astype(np.uint8))
        out.CopyInformation(self.reference)
        return out


#: plausible voxel spacing (mm) and largest field of view (mm) of a cardiac or phantom MRI stack: a
#: spacing written in m or um (a factor 1000) falls outside both
STACK_SPACING_MM = (0.01, 20.0)
STACK_FIELD_OF_VIEW_MM = (10.0, 1000.0)


def read_stack(path: str | Path) -> sitk.Image:
    """Read a 3D stack and check its header: a spatial transform, positive spacing, mm units.

    Raises :class:`InputError` (file, header field, problem) for a missing file, a non-3D image, a
    NIfTI header without a transform (``qform_code = sform_code = 0``) or without spacing
    (``pixdim`` <= 0), a spatial unit other than mm, and an empty or constant image.
    """
    path = require_file(path)
    header = _nifti_header(path)
    reader = sitk.ImageFileReader()
    reader.SetFileName(str(path))
    try:
        reader.ReadImageInformation()
    except RuntimeError as error:
        raise InputError(
            path, None, f"not an image SimpleITK reads: {str(error).splitlines()[0]}"
        ) from None
    if reader.GetDimension() != 3:
        raise InputError(path, "dim", f"expected a 3D stack, got {reader.GetDimension()}D")
    if header is not None:
        if header["qform_code"] == 0 and header["sform_code"] == 0:
            raise InputError(
                path,
                "qform_code/sform_code",
                "header has no spatial transform: spacing and orientation unknown",
            )
        pixdim = header["pixdim"]
        if not all(np.isfinite(pixdim)) or min(pixdim) <= 0:
            raise InputError(
                path, "pixdim", f"header has no voxel spacing (pixdim[1:4] = {list(pixdim)})"
            )
        if header["units"] not in (0, 2):
            raise InputError(
                path, "xyzt_units", f"spatial unit code {header['units']}, expected 2 (mm)"
            )
    spacing = reader.GetSpacing()
    if min(spacing) <= 0:
        raise InputError(path, "spacing", f"non-positive voxel spacing {spacing}")
    field_of_view_mm = [n * h for n, h in zip(reader.GetSize(), spacing, strict=True)]
    if (
        not (STACK_SPACING_MM[0] <= min(spacing) and max(spacing) <= STACK_SPACING_MM[1])
        or not STACK_FIELD_OF_VIEW_MM[0] <= max(field_of_view_mm) <= STACK_FIELD_OF_VIEW_MM[1]
    ):
        raise InputError(
            path,
            "spacing",
            f"voxel spacing {tuple(round(h, 6) for h in spacing)} mm gives a "
            f"field of view of {[round(f, 3) for f in field_of_view_mm]} mm: "
            "not a heart or phantom stack (spacing in m or um?)",
        )
    if min(reader.GetSize()) < 2:
        raise InputError(path, "dim", f"empty stack of size {reader.GetSize()}")
    try:
        image = reader.Execute()
    except RuntimeError as error:
        raise InputError(
            path, None, f"SimpleITK cannot read the voxels: {str(error).splitlines()[0]}"
        ) from None
    array = sitk.GetArrayViewFromImage(image)
    low, high = float(array.min()), float(array.max())
    if not (np.isfinite(low) and np.isfinite(high)):
        raise InputError(path, "intensity", "image holds non-finite values")
    if high == low:
        raise InputError(
            path, "intensity", f"image is constant (every voxel = {low:g}): nothing to segment"
        )
    return sitk.Cast(image, sitk.sitkFloat32)


def _nifti_header(path: Path) -> dict | None:
    """The NIfTI-1 header fields that carry the geometry, read from the file's own bytes, after a
    check that the voxel data are complete.

    ITK's NIfTI reader silently replaces a zero ``pixdim`` by 1 mm, so the check reads the header:
    ``sizeof_hdr`` (int32 at byte 0, = 348), ``dim`` (int16 x 8 at 40), ``bitpix`` (int16 at 72),
    ``pixdim`` (float32 x 8 at 76), ``vox_offset`` (float32 at 108), ``xyzt_units`` (byte 123),
    ``qform_code`` and ``sform_code`` (int16 at 252, 254). Gzip is recognised by its magic bytes,
    not by the name. A file shorter than vox_offset + the voxels' bytes (a truncated copy, which
    ITK may read with missing voxels) is refused. None for other formats.
    """
    name = path.name.lower()
    if not (name.endswith(".nii") or name.endswith(".nii.gz")):
        return None
    with open(path, "rb") as handle:
        compressed = handle.read(2) == b"\x1f\x8b"
    opener = gzip.open if compressed else open
    try:
        with opener(path, "rb") as handle:
            raw = handle.read(348)
            length = len(raw) + sum(len(chunk) for chunk in iter(lambda: handle.read(1 << 20), b""))
    except (EOFError, gzip.BadGzipFile, OSError) as error:
        raise InputError(path, None, f"truncated or damaged gzip stream: {error}") from None
    if len(raw) < 348:
        raise InputError(path, "header", "shorter than the 348-byte NIfTI-1 header")
    for order in "<>":
        if struct.unpack_from(order + "i", raw, 0)[0] == 348:
            break
    else:
        raise InputError(path, "sizeof_hdr", "not a NIfTI-1 header")
    dim = struct.unpack_from(order + "8h", raw, 40)
    voxels = int(np.prod([max(int(d), 1) for d in dim[1 : 1 + max(int(dim[0]), 0)]]))
    expected = (
        int(struct.unpack_from(order + "f", raw, 108)[0])
        + voxels * struct.unpack_from(order + "h", raw, 72)[0] // 8
    )
    if length < expected:
        raise InputError(
            path,
            None,
            f"truncated: {length} bytes of data where the header's dim and bitpix need {expected}",
        )
    return {
        "pixdim": struct.unpack_from(order + "8f", raw, 76)[1:4],
        "units": raw[123] & 7,
        "qform_code": struct.unpack_from(order + "h", raw, 252)[0],
        "sform_code": struct.unpack_from(order + "h", raw, 254)[0],
    }


def _bias_corrected(image: sitk.Image, params: SegmentationParams) -> sitk.Image:
    """N4 bias-field correction fitted on a shrunk copy, the field applied at full resolution."""
    shrink = [params.bias_shrink_factor] * 3
    shrink[2] = 1  # thick slices: do not shrink through-plane
    small = sitk.Shrink(image, shrink)
    corrector = sitk.N4BiasFieldCorrectionImageFilter()
    corrector.SetMaximumNumberOfIterations(list(params.bias_iterations))
    corrector.Execute(small)
    log_field = corrector.GetLogBiasFieldAsImage(image)
    return sitk.Cast(image / sitk.Exp(log_field), sitk.sitkFloat32)


def _threshold(smoothed: sitk.Image, values: np.ndarray, method: str | float) -> float:
    """Threshold value: a number, Otsu's (1979) threshold, or ``"half_maximum"``.

    ``half_maximum`` is midway between the water and the hydrogel histogram peaks (the modes on
    either side of Otsu's threshold): a blurred step crosses its half-maximum at the true edge, and
    the modes, unlike the class means Otsu balances, are not pulled by partial-volume voxels or by
    the much larger number of water voxels.
    """
    if not isinstance(method, str):
        return float(method)
    otsu = sitk.OtsuThresholdImageFilter()
    otsu.Execute(smoothed)
    split = float(otsu.GetThreshold())
    if method == "otsu":
        return split
    counts, edges = np.histogram(values, bins=512)
    counts = ndimage.gaussian_filter1d(counts.astype(float), 2.0)
    centres = 0.5 * (edges[1:] + edges[:-1])
    low, high = centres < split, centres >= split
    if not low.any() or not high.any():
        return split
    water = centres[low][np.argmax(counts[low])]
    gel = centres[high][np.argmax(counts[high])]
    return float(0.5 * (water + gel))


def segment(path: str | Path, params: SegmentationParams) -> Segmentation:
    """Segment the phantom body (hydrogel) of the stack at ``path``; see the module docstring."""
    path = Path(path)
    image = read_stack(path)
    if params.bias_correction:
        image = _bias_corrected(image, params)
    smoothed = image
    for axis, sigma in enumerate(params.gaussian_sigma_mm):
        if sigma > 0:
            smoothed = sitk.RecursiveGaussian(
                smoothed, sigma, False, sitk.RecursiveGaussianImageFilter.ZeroOrder, axis
            )
    values = sitk.GetArrayFromImage(smoothed)
    threshold = _threshold(smoothed, values, params.threshold)
    body = values > threshold
    if not body.any():
        raise InputError(
            path,
            THRESHOLD_FIELD,
            f"threshold {threshold:g} leaves no voxel (image max {values.max():g})",
        )
    if body.all():
        raise InputError(
            path,
            THRESHOLD_FIELD,
            f"threshold {threshold:g} keeps every voxel (image min {values.min():g})",
        )

    if params.opening_radius_px > 0:
        disk = ndimage.generate_binary_structure(2, 1)
        disk = ndimage.iterate_structure(disk, params.opening_radius_px)
        body = ndimage.binary_opening(body, structure=disk[None, :, :])

    voxel_ml = float(np.prod(image.GetSpacing())) / 1000.0
    labels, count = ndimage.label(body)
    if count == 0:
        raise InputError(
            path, "mesh.segmentation.opening_radius_px", "the opening removes every voxel"
        )
    sizes = np.bincount(labels.ravel())[1:]
    order = np.argsort(sizes)[::-1]
    largest = sizes[order[0]]
    if count > 1 and sizes[order[1]] > params.isolated_max_fraction * largest:
        raise InputError(
            path,
            "segmentation",
            f"{count} separate bodies, the two largest "
            f"{largest * voxel_ml:.1f} mL and {sizes[order[1]] * voxel_ml:.1f} "
            "mL (more than mesh.segmentation.isolated_max_fraction = "
            f"{params.isolated_max_fraction} of the largest): expected one phantom",
        )
    removed = [float(sizes[i] * voxel_ml) for i in order[1:]]
    body = labels == order[0] + 1

    filled = ndimage.binary_fill_holes(body)
    filled_ml = float((filled & ~body).sum()) * voxel_ml
    openings = _cavity_openings(filled)
    if openings != params.expected_cavities:
        raise InputError(
            path,
            "mesh.segmentation.expected_cavities",
            f"the body's top slice has {openings} cavity "
            f"openings, expected {params.expected_cavities}",
        )
    return Segmentation(
        mask=filled.astype(np.uint8),
        reference=image,
        threshold=threshold,
        smoothed=values.astype(np.float32),
        contrast=float(np.median(values[filled]) - np.median(values[~filled])),
        removed_objects_ml=removed,
        filled_holes_ml=filled_ml,
        cavity_openings=openings,
    )


def _cavity_openings(mask: np.ndarray) -> int:
    """Number of holes of the body in its top slice (highest z that holds gel): the
    cavity openings."""
    slices = np.flatnonzero(mask.any(axis=(1, 2)))
    top = mask[slices[-1]]
    background, count = ndimage.label(~top)
    border = np.unique(
        np.concatenate([background[0], background[-1], background[:, 0], background[:, -1]])
    )
    return int(count - np.count_nonzero(border))


def dice(a: np.ndarray, b: np.ndarray) -> float:
    """Dice coefficient 2|A n B| / (|A| + |B|)."""
    a, b = np.asarray(a, bool), np.asarray(b, bool)
    return float(2.0 * np.count_nonzero(a & b) / (np.count_nonzero(a) + np.count_nonzero(b)))


def surface_distances_mm(
    a: np.ndarray, b: np.ndarray, spacing_zyx: tuple[float, float, float]
) -> np.ndarray:
    """Distances (mm) from each boundary voxel of A to the boundary of B and from B's to A's.

    Boundary voxels are mask voxels with a 6-neighbour outside; distances are exact Euclidean
    distance transforms with anisotropic sampling. The 95th percentile of the result is the usual
    HD95 surface distance.
    """
    a, b = np.asarray(a, bool), np.asarray(b, bool)

    def boundary(m: np.ndarray) -> np.ndarray:
        return m & ~ndimage.binary_erosion(m, border_value=0)

    ba, bb = boundary(a), boundary(b)
    to_b = ndimage.distance_transform_edt(~bb, sampling=spacing_zyx)
    to_a = ndimage.distance_transform_edt(~ba, sampling=spacing_zyx)
    return np.concatenate([to_b[ba], to_a[bb]])
