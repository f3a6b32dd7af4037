"""The phantom sweep-run store: a run reads back as written, the surrogate is built from stored
runs, and a damaged file is refused in one line naming the file and the field."""

import h5py
import numpy as np
import pytest

from cardiocal.discrepancy.phantom import read_sweep
from cardiocal.discrepancy.sweep_store import SweepRun
from cardiocal.errors import InputError
from cardiocal.io import Meta
from cardiocal.phantom.simulate import PhantomRun

TIME_S = np.linspace(0.0, 1.0, 11)
MARKERS = (1, 2, 4)


def run_of(scale: float) -> PhantomRun:
    """Markers moving as scale * t * (1, 2, 3) mm with the gradient of that displacement field."""
    rng = np.random.default_rng(3)
    displacement = scale * TIME_S[:, None, None] * np.array([1.0, 2.0, 3.0])[None, None, :]
    displacement = np.repeat(displacement, len(MARKERS), axis=1)
    gradient = rng.normal(size=(TIME_S.size, len(MARKERS), 3, 3))
    return PhantomRun(TIME_S, MARKERS, rng.normal(size=(3, 3)), displacement, None, gradient)


def test_a_run_reads_back_as_written(tmp_path):
    written = SweepRun("base_compliance", 2.5, run_of(1.5))
    written.write(tmp_path / "run.h5", Meta())
    read = SweepRun.read(tmp_path / "run.h5")
    assert (read.candidate, read.value) == ("base_compliance", 2.5)
    assert read.run.marker_ids == MARKERS
    for field in ("time_s", "marker_reference_mm", "marker_displacement_mm"):
        np.testing.assert_array_equal(getattr(read.run, field), getattr(written.run, field))
    np.testing.assert_array_equal(
        read.run.marker_displacement_gradient, written.run.marker_displacement_gradient
    )


def test_the_surrogate_interpolates_the_stored_runs(tmp_path):
    """Runs at c = 0 (baseline), 1 and 2 of a response linear in c: the surrogate at c = 0.5 is
    the exact midpoint of the stored trajectories (PCHIP reproduces a linear response)."""
    paths = []
    for value in (0.0, 1.0, 2.0):
        name = "baseline" if value == 0.0 else "base_compliance"
        path = tmp_path / f"{name}~{value:g}.h5"
        SweepRun(name, value, run_of(1.0 + value)).write(path, Meta())
        paths.append(path)
    trajectories = read_sweep(paths)
    np.testing.assert_allclose(
        trajectories.at("base_compliance", 0.5),
        run_of(1.5).marker_displacement_mm,
        rtol=1e-12,
        atol=1e-12,
    )


def test_a_sweep_without_its_baseline_is_refused(tmp_path):
    SweepRun("base_compliance", 1.0, run_of(2.0)).write(tmp_path / "one.h5", Meta())
    with pytest.raises(ValueError, match="no baseline run"):
        read_sweep([tmp_path / "one.h5"])


@pytest.mark.parametrize(
    ("damage", "message"),
    [
        (
            lambda h: h.__delitem__("marker_displacement_gradient"),
            "marker_displacement_gradient: missing dataset",
        ),
        (
            lambda h: h["marker_reference_mm"].attrs.__setitem__("units", "m"),
            "marker_reference_mm: units 'm', expected 'mm'",
        ),
        (lambda h: h.attrs.__delitem__("value"), "value: missing attribute"),
    ],
)
def test_a_damaged_sweep_file_names_the_field(tmp_path, damage, message):
    path = tmp_path / "run.h5"
    SweepRun("baseline", 0.0, run_of(1.0)).write(path, Meta())
    with h5py.File(path, "r+") as handle:
        damage(handle)
    with pytest.raises(InputError, match=f"{path}: {message}"):
        SweepRun.read(path)


def test_a_displacement_of_another_length_is_refused(tmp_path):
    path = tmp_path / "run.h5"
    SweepRun("baseline", 0.0, run_of(1.0)).write(path, Meta())
    with h5py.File(path, "r+") as handle:
        data = handle["marker_displacement_mm"][()][:-1]
        del handle["marker_displacement_mm"]
        handle["marker_displacement_mm"] = data
        handle["marker_displacement_mm"].attrs["units"] = "mm"
    with pytest.raises(InputError, match=r"marker_displacement_mm: shape \(10, 3, 3\)"):
        SweepRun.read(path)


def test_a_file_no_store_wrote_is_refused(tmp_path):
    with h5py.File(tmp_path / "foreign.h5", "w") as handle:
        handle.attrs["candidate"] = "baseline"
    with pytest.raises(InputError, match="meta.layout"):
        SweepRun.read(tmp_path / "foreign.h5")
