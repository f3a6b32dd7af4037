"""Atomic writers: an interrupted write leaves nothing at the destination; provenance is stored."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from cardiocal.io import Meta, atomic_hdf5, atomic_path, put_dataset, write_json


def test_failed_write_leaves_no_file(tmp_path):
    out = tmp_path / "result.h5"
    with pytest.raises(RuntimeError):
        with atomic_hdf5(out) as handle:
            put_dataset(handle, "pressure_kpa", np.ones(3), "kPa")
            raise RuntimeError("killed mid-write")
    assert list(tmp_path.iterdir()) == []


def test_previous_result_survives_a_failed_rewrite(tmp_path):
    out = tmp_path / "result.json"
    write_json(out, {"value": 1})
    with pytest.raises(TypeError):
        write_json(out, {"value": object()})
    assert out.read_text().count('"value": 1') == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["result.json"]


def test_two_writers_of_one_file_each_complete_and_the_last_rename_wins(tmp_path):
    """Interleaved writers of one destination (two processes caching one mesh) get their own
    temporary files: neither renames the other's away, and the destination holds the last one."""
    out = tmp_path / "mesh.vtu"
    with atomic_path(out) as first, atomic_path(out) as second:
        assert first != second and first.parent == second.parent == tmp_path
        first.write_text("first")
        second.write_text("second")
    assert out.read_text() == "first"  # the outer block's rename comes last
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mesh.vtu"]


def test_meta_records_provenance(tmp_path):
    source = tmp_path / "in.csv"
    source.write_text("a\n1\n")
    out = tmp_path / "r.h5"
    with atomic_hdf5(out, Meta(params={"mu_kpa": 36.75}, inputs=(str(source),))) as handle:
        put_dataset(handle, "time_s", [0.0, 1.0], "s")
    with h5py.File(out) as handle:
        meta = handle["meta"]
        assert len(meta.attrs["config_hash"]) == 16
        assert (
            meta["input_sha256"].attrs[str(source)]
            == __import__("hashlib").sha256(b"a\n1\n").hexdigest()
        )
        assert handle["time_s"].attrs["units"] == "s"


def test_a_store_reads_only_its_own_layout(tmp_path):
    """A file written by another store, or by an earlier version of the same one, is refused in
    one line naming ``meta.layout`` and both layouts; the right layout opens."""
    from cardiocal.errors import InputError
    from cardiocal.io import open_hdf5

    with atomic_hdf5(tmp_path / "a.h5", Meta(), "cardiocal.some_store/2") as handle:
        handle["x"] = 1.0
    with open_hdf5(tmp_path / "a.h5", "cardiocal.some_store/2") as handle:
        assert handle["x"][()] == 1.0
    for expected in ("cardiocal.some_store/3", "cardiocal.other_store/2"):
        with pytest.raises(InputError) as error:
            open_hdf5(tmp_path / "a.h5", expected)
        assert error.value.field == "meta.layout"
        assert "'cardiocal.some_store/2', expected " + repr(expected) in str(error.value)
    with atomic_hdf5(tmp_path / "old.h5", Meta()) as handle:  # a file with no layout at all
        pass
    with pytest.raises(InputError, match="meta.layout: None, expected"):
        open_hdf5(tmp_path / "old.h5", "cardiocal.some_store/2")
