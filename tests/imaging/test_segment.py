"""Segmentation of the shipped MRI stack against the truth shape, and its one-line input errors."""

from __future__ import annotations

import gzip
import struct
from pathlib import Path

import numpy as np
import pytest
import SimpleITK as sitk

from cardiocal.errors import InputError
from cardiocal.imaging.mri import write_nifti
from cardiocal.imaging.segment import (
    SegmentationParams,
    dice,
    read_stack,
    segment,
    surface_distances_mm,
)
from cardiocal.mesh.stage import run_segment_mri
from cardiocal.synth.phantom import MriProtocol, PhantomGeometry, truth_masks

STACK = Path(__file__).resolve().parents[2] / "data" / "raw" / "mri" / "short_axis.nii.gz"
FAST = SegmentationParams(bias_correction=False)


@pytest.fixture(scope="module")
def geometry(truth) -> PhantomGeometry:
    return PhantomGeometry.from_truth(truth)


@pytest.fixture(scope="module")
def truth_mask(truth, geometry) -> np.ndarray:
    return truth_masks(geometry, MriProtocol.from_truth(truth))["solid"]


@pytest.fixture(scope="module")
def segmentation():
    return segment(STACK, SegmentationParams())


def test_stack_header_is_the_papers_protocol():
    image = read_stack(STACK)
    assert image.GetSize() == (125, 200, 37)
    assert np.allclose(image.GetSpacing(), (1.3, 1.0, 2.0))
    # slab edges on the base plane (z = 0) and below the apex plane (z = -70 mm)
    z_top = image.GetOrigin()[2] + 2.0 * (37 - 0.5)
    assert z_top == pytest.approx(2.0)
    assert STACK.stat().st_size < 5e6


def test_shipped_stack_is_the_truth_models_output(truth, tmp_path):
    """`cardiocal synth --stage mri` rewrites exactly the committed stack (seeded)."""
    from cardiocal.synth.phantom import synthesize

    (path,) = synthesize(truth, tmp_path, int(truth["seed"]))
    assert np.array_equal(
        sitk.GetArrayFromImage(sitk.ReadImage(str(path))),
        sitk.GetArrayFromImage(sitk.ReadImage(str(STACK))),
    )


def test_segmentation_matches_truth(segmentation, truth_mask):
    """Dice >= 0.95 and HD95 <= one voxel diagonal against the truth voxels (>= half solid)."""
    assert dice(segmentation.mask, truth_mask) >= 0.95
    spacing_zyx = tuple(reversed(segmentation.reference.GetSpacing()))
    diagonal = float(np.linalg.norm(spacing_zyx))
    hd95 = np.percentile(surface_distances_mm(segmentation.mask, truth_mask, spacing_zyx), 95)
    assert hd95 <= diagonal
    # the two cavities stay open to the base, the vial (the isolated object, 0.8 mL) is removed
    assert segmentation.cavity_openings == 2
    assert len(segmentation.removed_objects_ml) >= 1
    assert segmentation.removed_objects_ml[0] == pytest.approx(
        np.pi * 4.0**2 * 16.0 / 1000, rel=0.3
    )


def test_half_maximum_threshold_beats_otsu(truth_mask):
    """Otsu's threshold is pulled towards the numerous water voxels: a larger body than the
    truth's."""
    half = segment(STACK, FAST)
    otsu = segment(STACK, SegmentationParams(bias_correction=False, threshold="otsu"))
    truth_ml = truth_mask.sum() * half.voxel_volume_ml
    assert abs(half.volume_ml - truth_ml) < abs(otsu.volume_ml - truth_ml)
    assert otsu.volume_ml > truth_ml


def test_truth_volumes_closed_form(geometry):
    """The semi-analytic LV cavity volume equals the half-ellipsoid 2/3 pi a b c."""
    a, b, c = geometry.lv_inner_radii_mm
    exact = 2.0 / 3.0 * np.pi * a * b * c / 1000.0
    assert geometry.volumes_ml()["lv_cavity"] == pytest.approx(exact, rel=1e-4)


def test_truth_shape_is_cardiac_geometries_biv_ellipsoid(geometry, tmp_path):
    """cardiac-geometries-core's biv_ellipsoid with our parameters has its surfaces on our
    quadrics."""
    import meshio
    from cardiac_geometries_core import biv_ellipsoid

    lv, rv = np.asarray(geometry.lv_radii_mm), np.asarray(geometry.rv_radii_mm)
    path = biv_ellipsoid(
        tmp_path / "biv.msh",
        char_length=5.0,
        base_cut_z=0.5,
        box_size=400.0,
        rv_wall_thickness=geometry.rv_wall_mm,
        lv_wall_thickness=geometry.lv_wall_mm,
        rv_offset_x=geometry.rv_offset_x_mm,
        lv_radius_x=lv[0],
        lv_radius_y=lv[1],
        lv_radius_z=lv[2],
        rv_radius_x=rv[0],
        rv_radius_y=rv[1],
        rv_radius_z=rv[2],
    )
    mesh = meshio.read(path)
    names = {int(v[0]): k for k, v in mesh.field_data.items() if int(v[1]) == 2}
    tags = mesh.cell_data_dict["gmsh:physical"]["triangle"]
    triangles = mesh.cells_dict["triangle"]
    points = mesh.points

    def distance(name, nodes):
        return geometry.distance_to(name, points[nodes])

    surfaces = {
        "EPI": ("lv_outer", "rv_outer"),
        "LV": ("lv_inner",),
        "RV": ("rv_inner", "lv_outer"),
    }
    checked = set()
    for code, name in names.items():
        nodes = np.unique(triangles[tags == code])
        if name in surfaces and nodes.size:  # (its BASE group comes out empty: a math.isclose test)
            gap = np.min([distance(s, nodes) for s in surfaces[name]], axis=0)
            assert gap.max() < 0.05, name
            checked.add(name)
    assert checked == set(surfaces)


# -- bad input: one line naming the file and the cause, nothing written ----------------------------


def _image(array: np.ndarray, spacing=(1.3, 1.0, 2.0)) -> sitk.Image:
    image = sitk.GetImageFromArray(array)
    image.SetSpacing(spacing)
    return image


def _sphere_stack(centres, radius=6.0) -> np.ndarray:
    z, y, x = np.mgrid[0:16, 0:40, 0:60]
    pos = np.stack([x * 1.3, y * 1.0, z * 2.0], axis=-1)
    body = np.zeros(z.shape, bool)
    for c in centres:
        body |= np.linalg.norm(pos - np.asarray(c), axis=-1) < radius
    return np.where(body, 1000, 300).astype(np.uint16)


def _patch_header(path: Path, out: Path, offset: int, fmt: str, value) -> Path:
    """Rewrite one NIfTI-1 header field (byte offset, struct format) of a .nii.gz."""
    data = bytearray(gzip.decompress(path.read_bytes()))
    struct.pack_into("<" + fmt, data, offset, value)
    out.write_bytes(gzip.compress(bytes(data)))
    return out


def _one_line(error: pytest.ExceptionInfo, path: Path, cause: str) -> None:
    message = str(error.value)
    assert "\n" not in message and str(path) in message and cause in message


def test_constant_image(tmp_path):
    path = write_nifti(_image(np.full((8, 20, 20), 500, np.uint16)), tmp_path / "flat.nii.gz")
    with pytest.raises(InputError) as error:
        read_stack(path)
    _one_line(error, path, "constant")


def test_header_without_transform_or_spacing(tmp_path):
    good = write_nifti(_image(_sphere_stack([(39, 20, 16)])), tmp_path / "good.nii.gz")
    no_transform = _patch_header(good, tmp_path / "no_xform.nii.gz", 252, "h", 0)  # qform_code
    _patch_header(no_transform, no_transform, 254, "h", 0)  # sform_code
    with pytest.raises(InputError) as error:
        read_stack(no_transform)
    _one_line(error, no_transform, "qform_code/sform_code")
    no_spacing = _patch_header(good, tmp_path / "no_pixdim.nii.gz", 80, "f", 0.0)  # pixdim[1]
    with pytest.raises(InputError) as error:
        read_stack(no_spacing)
    _one_line(error, no_spacing, "pixdim")


@pytest.mark.parametrize(
    "threshold, word", [(1.0e6, "leaves no voxel"), (-1.0, "keeps every voxel")]
)
def test_threshold_leaving_nothing_or_everything(tmp_path, threshold, word):
    path = write_nifti(_image(_sphere_stack([(39, 20, 16)])), tmp_path / "one.nii.gz")
    with pytest.raises(InputError) as error:
        segment(
            path,
            SegmentationParams(bias_correction=False, threshold=threshold, expected_cavities=0),
        )
    _one_line(error, path, "mesh.segmentation.threshold")
    assert word in str(error.value)


def test_two_bodies_is_an_error_and_writes_nothing(tmp_path):
    path = write_nifti(_image(_sphere_stack([(20, 20, 16), (58, 20, 16)])), tmp_path / "two.nii.gz")
    outputs = [tmp_path / name for name in ("mask.nii.gz", "level.nii.gz", "summary.json")]
    section = {"bias_correction": False, "expected_cavities": 0}
    with pytest.raises(InputError) as error:
        run_segment_mri(path, *outputs, section, {})
    _one_line(error, path, "2 separate bodies")
    assert not any(p.exists() for p in outputs)
    # one sphere alone passes the same checks
    single = write_nifti(_image(_sphere_stack([(39, 20, 16)])), tmp_path / "one.nii.gz")
    assert segment(single, SegmentationParams(**section)).volume_ml == pytest.approx(
        4 / 3 * np.pi * 6.0**3 / 1000, rel=0.15
    )
