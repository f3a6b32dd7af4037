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


def test_the_registration_error_draws_are_stored_in_order_and_checked(tmp_path):
    import dataclasses

    time_s = np.arange(5) * 0.05
    draws = [{"A": {c: (k + 1) * 0.001 * np.arange(5.0) for c in COMPONENTS}} for k in range(3)]
    dataclasses.replace(_store(time_s), registration_error=draws).write(tmp_path / "s.h5", Meta())
    read = SectorStrains.read(tmp_path / "s.h5")
    assert read.registration_error is not None and len(read.registration_error) == 3
    for k in range(3):
        np.testing.assert_array_equal(read.registration_error[k]["A"]["Err"], draws[k]["A"]["Err"])
    _store(time_s).write(tmp_path / "none.h5", Meta())
    assert SectorStrains.read(tmp_path / "none.h5").registration_error is None
    with h5py.File(tmp_path / "s.h5", "r+") as handle:
        del handle["registration_error/draw_1/A/Ezz"]
    with pytest.raises(InputError, match=r"s.h5: registration_error/draw_1/A/Ezz: missing"):
        SectorStrains.read(tmp_path / "s.h5")


def test_the_strain_comparison_is_checked_both_ways_and_its_caption_names_every_sector(tmp_path):
    """compare_sector_strains' output goes through the store (layout, schema); a damaged file is
    one line naming the key; the caption lists each sector, not the sector named like the case."""
    import json

    from cardiocal.findings import strain_numbers
    from cardiocal.imaging.bsdir import compare_sector_strains
    from cardiocal.imaging.strain_store import read_strain_comparison, write_strain_comparison
    from cardiocal.io import write_json

    t = np.linspace(0.0, 1.0, 6)
    bsdir = {s: {c: k * t for k, c in enumerate(COMPONENTS, 1)} for s in ("A", "B")}
    fe = {s: {c: 0.5 * v for c, v in components.items()} for s, components in bsdir.items()}
    comparison = compare_sector_strains(bsdir, fe)
    write_strain_comparison(tmp_path / "c.json", comparison, Meta())
    read = read_strain_comparison(tmp_path / "c.json")
    assert read["peak_strain"]["B"]["Ezz"] == {"bsdir": 2.0, "fe": 1.0}
    caption = strain_numbers(read)
    assert "sector A:" in caption and "sector B:" in caption
    damaged = json.loads((tmp_path / "c.json").read_text())
    del damaged["rmse"]["A"]["Erz"]
    write_json(tmp_path / "d.json", damaged)
    with pytest.raises(InputError) as error:
        read_strain_comparison(tmp_path / "d.json")
    assert error.value.field == "rmse.A"
    with pytest.raises(ValueError, match="rmse"):
        write_strain_comparison(tmp_path / "e.json", {**comparison, "rmse": {}}, Meta())
