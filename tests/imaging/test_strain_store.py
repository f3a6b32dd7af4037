"""The store of one case's tagged-MRI sector strains (``results/strain/case_<X>.h5``)."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from cardiocal.errors import InputError
from cardiocal.imaging.bsdir import COMPONENTS
from cardiocal.imaging.strain_store import SectorStrains
from cardiocal.io import Meta


def _store(time_s: np.ndarray) -> SectorStrains:
    ramp = {"A": {c: np.linspace(0.0, 0.1, time_s.size) for c in COMPONENTS}}
    return SectorStrains(time_s, ramp, ramp, {"A": np.zeros((3, 4))})


def test_the_strain_store_reads_what_it_wrote_and_names_a_bad_field(tmp_path):
    written = _store(np.arange(5) * 0.05)
    written.write(tmp_path / "s.h5", Meta())
    read = SectorStrains.read(tmp_path / "s.h5")
    np.testing.assert_array_equal(read.bsdir["A"]["Ezz"], written.bsdir["A"]["Ezz"])
    np.testing.assert_array_equal(read.reference_points_mm["A"], written.reference_points_mm["A"])
    with h5py.File(tmp_path / "s.h5", "r+") as handle:
        handle["bsdir/A/Erz"][2] = np.nan
    with pytest.raises(InputError, match=r"s.h5: bsdir/A/Erz: contains NaN"):
        SectorStrains.read(tmp_path / "s.h5")
    (tmp_path / "t.h5").write_bytes(b"not hdf5")
    with pytest.raises(InputError, match=r"t.h5: not a readable HDF5 file"):
        SectorStrains.read(tmp_path / "t.h5")
