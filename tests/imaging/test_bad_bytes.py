"""Image readers judge a file by its bytes, not its name.

A stack truncated to 98 % of its bytes, and a foreign or truncated file given as a tagged series,
are refused with one line naming the file (not segmented, not h5py's bare ``OSError``); an
uncompressed NIfTI named ``.nii.gz``, which SimpleITK reads, is read (not refused with a raw
``BadGzipFile`` in the header check).
"""

from __future__ import annotations

import gzip
import shutil

import numpy as np
import pytest
import SimpleITK as sitk

from cardiocal.errors import InputError
from cardiocal.imaging.segment import read_stack
from cardiocal.imaging.tagged_io import read_tagged_series


@pytest.fixture
def stack_nii(tmp_path):
    image = sitk.GetImageFromArray(
        np.random.default_rng(0).normal(100.0, 10.0, (6, 16, 16)).astype(np.float32)
    )
    image.SetSpacing((0.5, 0.5, 2.0))
    path = tmp_path / "stack.nii"
    sitk.WriteImage(image, str(path))
    return path


def test_an_uncompressed_stack_named_gz_is_read(stack_nii, tmp_path):
    misnamed = tmp_path / "misnamed.nii.gz"
    shutil.copy(stack_nii, misnamed)
    assert read_stack(misnamed).GetSize() == (16, 16, 6)


@pytest.mark.parametrize("compressed", [False, True])
def test_a_truncated_stack_is_refused(stack_nii, tmp_path, compressed):
    data = stack_nii.read_bytes()
    if compressed:
        data = gzip.compress(data)
    path = tmp_path / ("cut.nii.gz" if compressed else "cut.nii")
    path.write_bytes(data[: int(0.98 * len(data))])
    with pytest.raises(InputError, match=r"cut.nii(.gz)?: truncated"):
        read_stack(path)


def test_a_folder_given_as_the_stack_is_named(tmp_path):
    with pytest.raises(InputError, match=r": a folder, where a file is expected$"):
        read_stack(tmp_path)


@pytest.mark.parametrize("damage", ["foreign", "truncated"])
def test_a_damaged_tagged_series_is_named(repo_root, tmp_path, damage):
    path = tmp_path / "case_A.h5"
    shipped = (repo_root / "data" / "raw" / "tagged" / "case_A.h5").read_bytes()
    path.write_bytes(
        b"time_s,frame\n0,1\n" if damage == "foreign" else shipped[: int(0.5 * len(shipped))]
    )
    with pytest.raises(InputError, match=r"case_A.h5: not a readable HDF5 file"):
        read_tagged_series(path)


@pytest.mark.parametrize("spacing_mm", [(0.0005, 0.0005, 0.002), (500.0, 500.0, 2000.0)])
def test_a_spacing_in_the_wrong_unit_is_refused(tmp_path, spacing_mm):
    """A spacing written in m (or um) puts the field of view at a fraction of a mm (or metres)."""
    image = sitk.GetImageFromArray(
        np.random.default_rng(0).normal(100.0, 10.0, (6, 16, 16)).astype(np.float32)
    )
    image.SetSpacing(spacing_mm)
    path = tmp_path / "stack.nii"
    sitk.WriteImage(image, str(path))
    with pytest.raises(
        InputError, match=r"stack.nii: spacing: voxel spacing .* not a heart or phantom stack"
    ):
        read_stack(path)
