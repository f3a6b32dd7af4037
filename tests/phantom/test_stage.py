"""The phantom stage end to end on the tube: data from a truth run with an elastic base, the
fixed-base model simulated and compared: the model under-estimates |w| (Zhu 2014, section 5.1),
the wall keeps its volume, and the output carries what the report needs."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from cardiocal.fe import Options
from cardiocal.io import Meta
from cardiocal.motion import read_cameras, read_marker_tracks, run_fit_apex_motion
from cardiocal.phantom.compare import marker_metrics
from cardiocal.phantom.markers import MarkerView, measured_components
from cardiocal.phantom.simulate import PhantomRun
from cardiocal.phantom.stage import PhantomSettings, run_phantom_case
from cardiocal.synth import markers as synth_markers
from cardiocal.synth.truth_run import run_truth_case

STAGE_PARAMS = {
    "shear_modulus_kpa": 36.75,
    "time_step_s": 0.1,
    "base_stiffness_kpa_per_mm": None,
    "markers": {"ids": [1, 2, 3], "camera": "top", "depth_axis": "+x", "depth_mm": 0.5, "surface": "epi"},
    "cavities": {"lv": "lv_endo"},
    "paths": {"1": {"z_mm": -20.0, "direction": [-1.0, 0.0, 0.0]}},
    "path_points": 7,
    "solver": {"relative_tolerance": 1e-8, "absolute_tolerance": 1e-10, "linear_solver": "pardiso"},
}


@pytest.fixture(scope="module")
def tube_case(tmp_path_factory, tube_phantom, tube_truth, motion_params):
    raw = tmp_path_factory.mktemp("raw")
    _, positions = run_truth_case(tube_phantom, tube_truth, "A", Options(progress=False))
    synth_markers.write_cameras_yaml(raw / "markers" / "cameras.yaml", tube_truth["cameras"], tube_truth["apex_plane"])
    synth_markers.write_tracks_csv(raw / "markers" / "case_A.csv", synth_markers.case_rows(tube_truth, "A", 1, 0, positions))
    out = tmp_path_factory.mktemp("results")
    run_fit_apex_motion(raw / "markers" / "case_A.csv", raw / "markers" / "cameras.yaml", out / "motion.h5", "A", motion_params)
    settings = PhantomSettings.from_params(STAGE_PARAMS, apex_marker=5)
    summary = run_phantom_case(tube_phantom, out / "motion.h5", raw / "markers" / "case_A.csv", raw / "markers" / "cameras.yaml", settings, out / "fe.h5", out / "fields.xdmf", Meta())
    return raw, out, summary


def test_wall_volume_is_conserved(tube_case):
    _, out, summary = tube_case
    assert summary["wall_volume_change_max"] < 1e-6
    with h5py.File(out / "fe.h5") as handle:
        lv = handle["cavities/lv_change_percent"][()]
        assert lv[0] == 0.0 and np.ptp(lv) > 0.5  # the cavity does change although the wall does not


def test_fixed_base_model_underestimates_w_of_an_elastically_supported_phantom(tube_case):
    raw, out, _ = tube_case
    rig = read_cameras(raw / "markers" / "cameras.yaml")
    tracks = read_marker_tracks(raw / "markers" / "case_A.csv", rig)
    measured = measured_components(tracks, rig, MarkerView.of(rig, "top", "+x"), [1, 2, 3])
    with h5py.File(out / "fe.h5") as handle:
        run = PhantomRun(handle["time_s"][()], tuple(handle["markers/ids"][()].tolist()), handle["markers/reference_mm"][()], handle["markers/displacement_mm"][()], solution=None)
    metrics = marker_metrics(run, measured)
    for marker in ("marker1", "marker2", "marker3"):
        assert metrics["w_peak_underestimate_mm"][marker] > 0.05, metrics
    noise_mm = 0.5 * 0.2  # pixel noise times scale
    assert max(metrics["rmse_mm"]["marker1"].values()) > noise_mm  # the misfit is more than noise


def test_outputs_for_the_report(tube_case):
    _, out, _ = tube_case
    with h5py.File(out / "fe.h5") as handle:
        assert handle["markers/displacement_mm"].attrs["units"] == "mm"
        assert set(handle["fields"]) == {"extension", "compression"}
        strain = handle["paths/1/extension/E_zz"][()]
        assert strain.shape == (7,) and np.all(strain > 0)  # extension stretches the wall axially
    assert (out / "fields.xdmf").is_file() and (out / "fields.h5").is_file()
