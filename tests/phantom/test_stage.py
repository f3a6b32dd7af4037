"""The phantom stage end to end on the tube: data from a truth run with an elastic base, the
fixed-base model simulated and compared: the model under-estimates |w| (Zhu 2014, section 5.1),
the wall keeps its volume, and the output carries what the report needs."""

from __future__ import annotations

import copy

import h5py
import numpy as np
import pytest

from cardiocal.errors import InputError
from cardiocal.fe import Options, write_xdmf
from cardiocal.io import Meta
from cardiocal.motion import read_apex_motion, run_fit_apex_motion
from cardiocal.phantom.compare import marker_metrics
from cardiocal.phantom.drive import BaseSupport
from cardiocal.phantom.fe_store import PhantomCase
from cardiocal.phantom.marker_store import screen_raw_markers
from cardiocal.phantom.stage import PhantomSettings, case_summary, simulate_phantom_case
from cardiocal.synth import markers as synth_markers
from cardiocal.synth.truth_run import run_truth_case, simulate_truth

STAGE_PARAMS = {
    "shear_modulus_kpa": 36.75,
    "time_step_s": 0.1,
    "base_stiffness_kpa_per_mm": None,
    "markers": {
        "ids": [1, 2, 3],
        "camera": "top",
        "depth_axis": "+x",
        "depth_mm": 0.5,
        "surface": "epi",
    },
    "cavities": {"lv": "lv_endo"},
    "paths": {"1": {"z_mm": -20.0, "direction": [-1.0, 0.0, 0.0]}},
    "path_points": 7,
    "solver": {"relative_tolerance": 1e-8, "absolute_tolerance": 1e-10, "linear_solver": "pardiso"},
}


def _stage_on_tube(tmp_path_factory, phantom, truth, motion_params):
    """Markers from a truth run, apex motion fitted, the fixed-base model simulated: (raw, out,
    summary)."""
    raw = tmp_path_factory.mktemp("raw")
    _, positions = run_truth_case(phantom, truth, "A", Options(progress=False))
    synth_markers.write_cameras_yaml(
        raw / "markers" / "cameras.yaml", truth["cameras"], truth["apex_plane"]
    )
    synth_markers.write_tracks_csv(
        raw / "markers" / "case_A.csv", synth_markers.case_rows(truth, "A", 1, 0, positions)
    )
    out = tmp_path_factory.mktemp("results")
    run_fit_apex_motion(
        raw / "markers" / "case_A.csv",
        raw / "markers" / "cameras.yaml",
        out / "motion.h5",
        "A",
        motion_params,
    )
    settings = PhantomSettings.from_params(STAGE_PARAMS, apex_marker=5)
    screened = screen_raw_markers(
        raw / "markers" / "case_A.csv", raw / "markers" / "cameras.yaml", STAGE_PARAMS["markers"]
    )
    case = simulate_phantom_case(phantom, read_apex_motion(out / "motion.h5"), screened, settings)
    case.write(out / "fe.h5", Meta())
    write_xdmf(out / "fields.xdmf", case.run.solution)
    return raw, out, case_summary(case)


def _marker_metrics(raw, out) -> dict:
    measured = screen_raw_markers(
        raw / "markers" / "case_A.csv", raw / "markers" / "cameras.yaml", STAGE_PARAMS["markers"]
    ).components()
    return marker_metrics(PhantomCase.read(out / "fe.h5").run, measured)


def _noise_mm(truth) -> float:
    """Pixel noise of the marker camera in mm (truth: pixel_noise_px times the top camera's
    scale)."""
    cameras = truth["cameras"]
    return float(cameras["pixel_noise_px"]) * float(cameras["rig"]["top"]["scale_mm_per_px"])


@pytest.fixture(scope="module")
def tube_case(tmp_path_factory, tube_phantom, tube_truth, motion_params):
    return _stage_on_tube(tmp_path_factory, tube_phantom, tube_truth, motion_params)


@pytest.fixture(scope="module")
def self_consistent_case(tmp_path_factory, tube_phantom, tube_truth, motion_params):
    """The truth is the model itself: base fixed, the same mesh and material (an inverse crime)."""
    truth = copy.deepcopy(tube_truth)
    truth["truth_run"]["base_stiffness_kpa_per_mm"] = None
    return _stage_on_tube(tmp_path_factory, tube_phantom, truth, motion_params)


def test_wall_volume_is_conserved(tube_case):
    _, out, summary = tube_case
    assert summary["wall_volume_change_max"] < 1e-6
    with h5py.File(out / "fe.h5") as handle:
        lv = handle["cavities/lv_change_percent"][()]
        assert (
            lv[0] == 0.0 and np.ptp(lv) > 0.5
        )  # the cavity does change although the wall does not


def test_fixed_base_model_underestimates_w_of_an_elastically_supported_phantom(
    tube_case, tube_truth
):
    raw, out, _ = tube_case
    metrics = _marker_metrics(raw, out)
    for marker in ("marker1", "marker2", "marker3"):
        assert metrics["w_peak_underestimate_mm"][marker] > 0.05, metrics
    assert max(metrics["rmse_mm"]["marker1"].values()) > 1.5 * _noise_mm(
        tube_truth
    )  # the misfit is more than noise


def test_model_reproduces_its_own_truth_to_the_noise_level(self_consistent_case, tube_truth):
    """No hidden physics: every marker's v and w misfit is the camera noise (RMSE within 20 % of
    its SD, 0.1 mm; the fitted apex drive adds ~0.04 mm), and w at its extreme is unbiased."""
    raw, out, _ = self_consistent_case
    metrics = _marker_metrics(raw, out)
    noise = _noise_mm(tube_truth)
    for marker, components in metrics["rmse_mm"].items():
        for component, rmse in components.items():
            assert rmse < 1.2 * noise, (marker, component, metrics["rmse_mm"])
    for marker, bias in metrics["w_peak_underestimate_mm"].items():
        assert abs(bias) < noise, (marker, metrics["w_peak_underestimate_mm"])


def test_marker_motion_is_mesh_converged_within_2_percent(
    tube_phantom, tube_phantom_at, tube_truth
):
    """Grid independence (Zhu 2014, section 4.2.4: meshes A and B): the marker displacements of
    two meshes (element sizes 8 and 5.5 mm) differ by less than 2 % of their largest value."""
    fine = tube_phantom_at(5.5)
    fixed = BaseSupport(None)
    coarse_run = simulate_truth(
        tube_phantom, tube_truth, "A", base=fixed, options=Options(progress=False)
    )
    fine_run = simulate_truth(fine, tube_truth, "A", base=fixed, options=Options(progress=False))
    coarse, refined = coarse_run.marker_displacement_mm, fine_run.marker_displacement_mm
    relative = np.abs(coarse - refined).max() / np.abs(refined).max()
    assert 0.0 < relative < 0.02, relative


def test_outputs_for_the_report(tube_case):
    _, out, _ = tube_case
    with h5py.File(out / "fe.h5") as handle:
        assert handle["markers/displacement_mm"].attrs["units"] == "mm"
        assert set(handle["fields"]) == {"extension", "compression"}
        strain = handle["paths/1/extension/E_zz"][()]
        assert strain.shape == (7,) and np.all(strain > 0)  # extension stretches the wall axially
    assert (out / "fields.xdmf").is_file() and (out / "fields.h5").is_file()


def test_compliant_apex_bond_from_the_config(tube_case, tube_phantom, tmp_path):
    """``apex_attachment_stiffness_kpa_per_mm`` reaches the solver: a stiff bond (mu / k = 0.018 mm)
    slips by a little and moves the markers by under 1 % of their peak; the rigid run has no
    slip."""
    raw, out, _ = tube_case
    settings = PhantomSettings.from_params(
        {**STAGE_PARAMS, "apex_attachment_stiffness_kpa_per_mm": 2000.0}, apex_marker=5
    )
    markers = raw / "markers"
    screened = screen_raw_markers(
        markers / "case_A.csv", markers / "cameras.yaml", STAGE_PARAMS["markers"]
    )
    compliant_case = simulate_phantom_case(
        tube_phantom, read_apex_motion(out / "motion.h5"), screened, settings
    )
    compliant_case.write(tmp_path / "fe.h5", Meta())
    summary = case_summary(compliant_case)
    assert 0.0 < summary["apex_slip_max_mm"] < 0.1
    with h5py.File(out / "fe.h5") as rigid, h5py.File(tmp_path / "fe.h5") as compliant:
        assert (
            rigid.attrs["apex_attachment"].startswith("rigid")
            and "2000.0 kPa/mm" in compliant.attrs["apex_attachment"]
        )
        assert np.abs(rigid["apex_slip_mm"][()]).max() < 1e-12
        np.testing.assert_allclose(compliant["apex_slip_mm"][1:].max(), summary["apex_slip_max_mm"])
        u_rigid, u_compliant = (
            rigid["markers/displacement_mm"][()],
            compliant["markers/displacement_mm"][()],
        )
    difference = np.abs(u_compliant - u_rigid).max()
    assert 0.0 < difference < 0.01 * np.abs(u_rigid).max()


def test_the_fold_record_is_written_and_put_in_words(tube_case):
    """The stage records each step's smallest J at the element nodes (the tube at 8 mm does not
    fold: the summary says so), and the sentence on a folded cycle names its steps, J and place."""
    from cardiocal.phantom.stage import folds_in_words

    _, out, summary = tube_case
    with h5py.File(out / "fe.h5") as handle:
        minima = handle["quality/min_node_jacobian"][()]
        assert minima.shape == handle["time_s"].shape and minima[0] == 1.0
    assert summary["folded_steps"] == 0 and summary["min_node_jacobian"] == pytest.approx(
        minima[1:].min()
    )
    assert 0.0 < summary["min_node_jacobian"] < 1.0  # the apex rim compresses
    from cardiocal.findings import fe_numbers

    assert (
        f"no element folds (smallest J at an element node {summary['min_node_jacobian']:.2f})."
        in fe_numbers({"A": PhantomCase.read(out / "fe.h5")})
    )
    times = np.array([0.1, 0.2, 0.3, 0.4])
    minima, centroids = (
        np.array([0.6, -0.4, -1.05, 0.2]),
        np.array([[0.0, 0.0, -60.0], [1.0, 2.0, -66.7], [1.2, -1.1, -66.7], [0.0, 0.0, 0.0]]),
    )
    assert folds_in_words(minima, centroids, times) == (
        "an element folds at a node in 2 of 4 steps (t = 0.20 to 0.30 s; J = -1.05 at t = 0.30 s "
        "in the element at (1.2, -1.1, -66.7) mm): the solver's quadrature points do not see it, "
        "and the fields around it are not a deformation"
    )


def test_the_case_store_reads_back_what_it_wrote(tube_case, tube_phantom, tmp_path):
    """The store round trip: every array, the stored states as a Solution whose last state is the
    written one, the reference pressure balancing the law at F = I (p = mu for neo-Hookean)."""
    from cardiocal.phantom.fe_store import LAYOUT

    _, out, _ = tube_case
    case = PhantomCase.read(out / "fe.h5", states=True)
    again = tmp_path / "again.h5"
    case.write(again, Meta())
    reread = PhantomCase.read(again, states=True)
    np.testing.assert_array_equal(
        reread.run.marker_displacement_mm, case.run.marker_displacement_mm
    )
    np.testing.assert_array_equal(reread.cavity_volume_mm3["lv"], case.cavity_volume_mm3["lv"])
    np.testing.assert_array_equal(
        reread.paths["1"].strain["compression"]["rz"], case.paths["1"].strain["compression"]["rz"]
    )
    assert case.states is not None and reread.states is not None
    np.testing.assert_array_equal(reread.states.displacement_mm, case.states.displacement_mm)
    assert np.all(case.states.displacement_mm[0] == 0.0)
    np.testing.assert_allclose(case.states.pressure_kpa[0], case.shear_modulus_kpa, rtol=1e-14)
    assert case.states.relative_residuals.shape == (case.time_s.size - 1, 2)
    # as a Solution for post-processing: every state, the reference (t = 0) first
    solution = case.states.solution(tube_phantom, case.shear_modulus_kpa)
    np.testing.assert_array_equal(solution.times, case.time_s)
    np.testing.assert_array_equal(solution.displacement_mm[-1], case.states.displacement_mm[-1])
    with h5py.File(again) as handle:
        assert handle["meta"].attrs["layout"] == LAYOUT
    assert PhantomCase.read(again).states is None  # the large states only on request


@pytest.mark.parametrize(
    "edit, field",
    [
        (
            lambda h: h["meta"].attrs.__setitem__("layout", "cardiocal.phantom_fe_case/1"),
            "meta.layout",
        ),
        (lambda h: h.__delitem__("markers/reference_mm"), "markers/reference_mm"),
        (lambda h: h["apex_slip_mm"].attrs.__setitem__("units", "m"), "apex_slip_mm"),
        (lambda h: h.__delitem__("fields/compression"), "fields/compression"),
        (lambda h: h.__delitem__("paths/1/extension/E_rz"), "paths/1/extension/E_rz"),
    ],
)
def test_a_damaged_case_file_is_one_line_naming_the_field(tube_case, tmp_path, edit, field):
    import shutil

    _, out, _ = tube_case
    damaged = tmp_path / "fe.h5"
    shutil.copy(out / "fe.h5", damaged)
    with h5py.File(damaged, "r+") as handle:
        edit(handle)
    with pytest.raises(InputError) as error:
        PhantomCase.read(damaged)
    assert error.value.field == field and "\n" not in str(error.value), str(error.value)


def test_the_marker_comparison_store_checks_what_it_writes_and_reads(tube_case, tmp_path):
    """The case's comparison (metrics and volume range) round trips; a comparison missing a
    marker's w, or read from a file of another store, is refused in one line."""
    import json

    from cardiocal.io import write_json
    from cardiocal.phantom.compare_store import read_marker_comparison, write_marker_comparison

    raw, out, _ = tube_case
    metrics = _marker_metrics(raw, out)
    metrics["volume_change_percent"] = PhantomCase.read(out / "fe.h5").volume_change_range()
    write_marker_comparison(tmp_path / "m.json", metrics, Meta())
    assert read_marker_comparison(tmp_path / "m.json")["rmse_mm"] == metrics["rmse_mm"]
    damaged = json.loads((tmp_path / "m.json").read_text())
    del damaged["rmse_mm"]["marker1"]["w"]
    write_json(tmp_path / "d.json", damaged)
    with pytest.raises(InputError) as error:
        read_marker_comparison(tmp_path / "d.json")
    assert error.value.field == "rmse_mm.marker1"
    del damaged["meta"]
    with pytest.raises(ValueError, match="rmse_mm"):
        write_marker_comparison(tmp_path / "e.json", damaged, Meta())
    write_json(tmp_path / "f.json", metrics, Meta(), "cardiocal.discrepancy/2")
    with pytest.raises(InputError, match="meta.layout"):
        read_marker_comparison(tmp_path / "f.json")
