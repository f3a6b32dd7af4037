"""The 0D model's calibration on a pressure-volume loop: a recording the independent event-driven
code (:mod:`cardiocal.synth.cavity_truth`) writes from known parameters is read back from its
files and calibrated back to them."""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest
import yaml

from cardiocal.calibrate.cavity import PVCalibrationSettings, calibrate_pv_loop
from cardiocal.calibrate.pv_data import read_pv_loop
from cardiocal.errors import InputError
from cardiocal.muscle.batch import get_parameter, with_parameters
from cardiocal.synth.pv_loop import record, write_recording

#: the catheter of the recordings of these tests (the shipped phantom's)
CATHETER = {
    "sample_rate_hz": 1000,
    "parallel_conductance_m3": 8.0e-6,
    "drift_m3_per_s": 1.5e-7,
    "volume_noise_sd_m3": 3.0e-7,
    "pressure_noise_sd_pa": 40.0,
}


def perturbed_start(section, law):
    """A calibration's starting point away from the truth (the config's values): sigma0 x 0.85,
    Rp x 1.25, Cp x 0.8, the atrial pressure / 1.1 and the passive law / 1.2; the truth is then
    passive_scale 1.2 and atrial_pressure_scale 1.1."""
    start = copy.deepcopy(section)
    start["sigma0_pa"] *= 0.85
    start["circulation"]["Rp_pa_s_m3"] *= 1.25
    start["circulation"]["Cp_m3_per_pa"] *= 0.8
    start["atrial_pressure"]["pressure_pa"] = [
        p / 1.1 for p in section["atrial_pressure"]["pressure_pa"]
    ]
    weaker = with_parameters(
        law,
        {
            name: float(get_parameter(law, name)) / 1.2
            for name in ("passive.C0_pa", "passive.C2_pa")
        },
    )
    return start, weaker


def test_a_recording_of_known_parameters_is_calibrated_back_to_them(paper_beat, tmp_path):
    """Six beats the independent code writes, with the catheter's noise and drift, read back from
    their files and calibrated with the shipped settings (eight free parameters): every one within
    3 standard errors of the truth, the misfit that of the noise (reduced chi-square 1 within 0.1).
    All are identifiable but the passive law's and the atrial pressure's scales, which the flags
    name as correlated: the end-diastolic volume fixes the ratio of the filling pressure to the
    wall's stiffness far better than either (each is still known to 0.2 %)."""
    section, law, beat = paper_beat
    time_s, pressure, volume = record(beat, CATHETER, 6, 0.137, seed=2101)
    subject = {
        "heart_rate_bpm": 75.0,
        "first_beat_s": 0.137,
        "parallel_conductance_m3": CATHETER["parallel_conductance_m3"],
    }
    recording = read_pv_loop(*write_recording(tmp_path, time_s, pressure, volume, subject))
    start, weaker = perturbed_start(section, law)
    calibration = calibrate_pv_loop(
        recording, start, weaker, PVCalibrationSettings.from_config(start)
    )
    truth = {
        "sigma0_pa": section["sigma0_pa"],
        "passive_scale": 1.2,
        "circulation.Rp_pa_s_m3": section["circulation"]["Rp_pa_s_m3"],
        "circulation.Cp_m3_per_pa": section["circulation"]["Cp_m3_per_pa"],
        "circulation.Rd_pa_s_m3": section["circulation"]["Rd_pa_s_m3"],
        "circulation.Cd_m3_per_pa": section["circulation"]["Cd_m3_per_pa"],
        "atrial_pressure_scale": 1.1,
        "volume_drift_m3_per_s": CATHETER["drift_m3_per_s"],
    }
    fit = calibration.fit
    assert fit.converged and not fit.at_bound.any() and set(fit.names) == set(truth)
    scales = ("passive_scale", "atrial_pressure_scale")
    for name, value, se, identifiable in zip(
        fit.names, fit.value, fit.standard_error, fit.identifiable, strict=True
    ):
        assert abs(value - truth[name]) < 3.0 * se, (name, value, truth[name], se)
        assert identifiable == (name not in scales), (name, fit.reasons)
        assert se < 0.05 * abs(value), (name, se)
    i, j = (fit.names.index(name) for name in scales)
    assert fit.correlation[i, j] > 0.98
    assert calibration.pressure_noise_sd_pa == pytest.approx(
        CATHETER["pressure_noise_sd_pa"], rel=0.1
    )
    assert calibration.volume_noise_sd_m3 == pytest.approx(CATHETER["volume_noise_sd_m3"], rel=0.1)
    assert calibration.reduced_chi_square(recording) == pytest.approx(1.0, abs=0.1)


def test_a_subject_without_its_offset_needs_it_free(paper_beat, tmp_path):
    section, law, beat = paper_beat
    time_s, pressure, volume = record(beat, CATHETER, 3, 0.0, seed=2102)
    recording = read_pv_loop(
        *write_recording(
            tmp_path,
            time_s,
            pressure,
            volume,
            {"heart_rate_bpm": 75.0, "first_beat_s": 0.0, "parallel_conductance_m3": None},
        )
    )
    with pytest.raises(
        InputError,
        match=(
            r"cavity0d.calibration.free: the subject file of .*loop.csv gives no "
            r"parallel_conductance_m3, so the calibration must free it"
        ),
    ):
        calibrate_pv_loop(
            recording, section, law, PVCalibrationSettings.from_config(section), "config"
        )


def test_a_trial_point_without_a_periodic_beat_is_rejected_not_fatal(
    paper_beat, tmp_path, monkeypatch
):
    """A trial point of the fit whose beats reach no periodic state (here: every sigma0 above 0.97
    times the truth's) is rejected by the trust region, and the fit goes on from its last feasible
    point towards the truth, ending at the edge of what runs; the start itself must run, else the
    config's one-line error."""
    import cardiocal.calibrate.cavity as cavity
    from cardiocal.errors import ConvergenceError

    section, law, beat = paper_beat
    time_s, pressure, volume = record(beat, CATHETER, 3, 0.137, seed=2103)
    subject = {
        "heart_rate_bpm": 75.0,
        "first_beat_s": 0.137,
        "parallel_conductance_m3": CATHETER["parallel_conductance_m3"],
    }
    recording = read_pv_loop(*write_recording(tmp_path, time_s, pressure, volume, subject))
    start = copy.deepcopy(section)
    start["sigma0_pa"] *= 0.7
    start["calibration"]["free"] = ["sigma0_pa"]
    real_beat, tried = cavity.model_beat, []
    edge = 0.97 * section["sigma0_pa"]

    def failing_beat(section_, law_, period_s, values):
        tried.append(values["sigma0_pa"])
        if values["sigma0_pa"] > edge:
            raise ConvergenceError("config: cavity0d.max_cycles: no periodic steady state")
        return real_beat(section_, law_, period_s, values)

    monkeypatch.setattr(cavity, "model_beat", failing_beat)
    calibration = calibrate_pv_loop(recording, start, law, PVCalibrationSettings.from_config(start))
    feasible = [value for value in tried if value <= edge]
    assert any(value > edge for value in tried)
    # the fit ends on a point the model ran: one of the feasible trials, not past the edge
    fitted = calibration.fit.value[0]
    assert fitted <= edge and min(abs(v - fitted) for v in feasible) <= 1e-12 * edge
    assert calibration.fit.value[0] > 0.95 * section["sigma0_pa"]
    start["sigma0_pa"] = 1.2 * section["sigma0_pa"]
    with pytest.raises(ConvergenceError):
        calibrate_pv_loop(recording, start, law, PVCalibrationSettings.from_config(start))


def test_the_shipped_recording_reads(repo_root, config):
    recording = read_pv_loop(
        repo_root / "data/raw" / config["pv"]["loop"],
        repo_root / "data/raw" / config["pv"]["subject"],
    )
    assert recording.period_s == pytest.approx(0.8) and recording.beats == pytest.approx(
        8.0, abs=0.01
    )
    assert 5e-5 < recording.volume_m3.min() and recording.pressure_pa.max() > 5e3
    assert yaml.safe_load((repo_root / "data/raw/pv/subject.yaml").read_text())[
        "parallel_conductance_m3"
    ] == pytest.approx(8e-6)


def test_the_calibration_store_reads_back_what_it_wrote(paper_beat, tmp_path):
    """PVCalibrationRecord: write then read gives the same summary and traces; a file without
    one of its datasets is named with the dataset."""
    import h5py

    from cardiocal.calibrate.pv_store import PVCalibrationRecord
    from cardiocal.io import Meta

    section, law, beat = paper_beat
    time_s, pressure, volume = record(beat, CATHETER, 2, 0.0, seed=2103)
    recording = read_pv_loop(
        *write_recording(
            tmp_path,
            time_s,
            pressure,
            volume,
            {"heart_rate_bpm": 75.0, "first_beat_s": 0.0, "parallel_conductance_m3": 8e-6},
        )
    )
    section = copy.deepcopy(section)
    section["calibration"]["free"] = ["sigma0_pa", "volume_drift_m3_per_s"]
    written = PVCalibrationRecord.of(
        calibrate_pv_loop(recording, section, law, PVCalibrationSettings.from_config(section)),
        recording,
    )
    h5_path, json_path = tmp_path / "pv.h5", tmp_path / "pv.json"
    written.write(h5_path, json_path, Meta(params={}, inputs=()))
    read = PVCalibrationRecord.read(h5_path, json_path)
    assert {k: v for k, v in read.summary.items() if k != "meta"} == json.loads(
        json.dumps(written.summary, default=str)
    )
    for group in ("recording", "beat"):
        for name, values in getattr(written, group).items():
            assert np.array_equal(getattr(read, group)[name], values), (group, name)
    with h5py.File(h5_path, "a") as handle:
        del handle["beat/volume_m3"]
    with pytest.raises(InputError, match=r"pv.h5: beat/volume_m3: missing dataset"):
        PVCalibrationRecord.read(h5_path, json_path)


def test_a_restrained_ventricle_is_calibrated_back_with_its_restraint(config, tmp_path):
    """A recording of a ventricle with a pericardial restraint (the independent code, the
    restraint on its sphere): calibrated with the restraint's stiffness and free volume freed, every
    parameter within 3 standard errors of the truth and the misfit that of the noise; held at no
    restraint, the fit misses by far more than the noise."""
    from cardiocal.muscle.config import law_from_config
    from cardiocal.synth.cavity_truth import event_cavity_from_config, simulate_event_loop

    section = copy.deepcopy(config["cavity0d"])
    section["pericardial_restraint"] = {"stiffness_pa": 900.0, "free_volume_m3": 1.1e-4}
    law = law_from_config(config["fiber"]["law"], "config", "fiber.law")
    model = event_cavity_from_config(section, law)
    beat = simulate_event_loop(
        model, float(section["initial_arterial_pressure_pa"]), 1e-3, rtol=1e-6
    )
    time_s, pressure, volume = record(beat, CATHETER, 6, 0.137, seed=2104)
    recording = read_pv_loop(
        *write_recording(
            tmp_path,
            time_s,
            pressure,
            volume,
            {"heart_rate_bpm": 75.0, "first_beat_s": 0.137, "parallel_conductance_m3": 8e-6},
        )
    )
    start = copy.deepcopy(section)
    start["pericardial_restraint"] = {"stiffness_pa": 500.0, "free_volume_m3": 1.2e-4}
    start["sigma0_pa"] *= 0.9
    start["calibration"]["free"] = [
        "sigma0_pa",
        "circulation.Rp_pa_s_m3",
        "pericardial_restraint.stiffness_pa",
        "pericardial_restraint.free_volume_m3",
        "volume_drift_m3_per_s",
    ]
    start["calibration"]["bounds"].update(
        {
            "pericardial_restraint.stiffness_pa": [0.0, 1e5],
            "pericardial_restraint.free_volume_m3": [5e-5, 2e-4],
        }
    )
    fit = calibrate_pv_loop(recording, start, law, PVCalibrationSettings.from_config(start))
    truth = {
        "sigma0_pa": section["sigma0_pa"],
        "circulation.Rp_pa_s_m3": section["circulation"]["Rp_pa_s_m3"],
        "pericardial_restraint.stiffness_pa": 900.0,
        "pericardial_restraint.free_volume_m3": 1.1e-4,
        "volume_drift_m3_per_s": CATHETER["drift_m3_per_s"],
    }
    assert fit.fit.converged and fit.reduced_chi_square(recording) == pytest.approx(1.0, abs=0.1)
    for name, value, se in zip(fit.fit.names, fit.fit.value, fit.fit.standard_error, strict=True):
        assert abs(value - truth[name]) < 3.0 * se, (name, value, truth[name], se)
    start["calibration"]["free"] = ["sigma0_pa", "circulation.Rp_pa_s_m3", "volume_drift_m3_per_s"]
    start["pericardial_restraint"]["stiffness_pa"] = 0.0
    assert (
        calibrate_pv_loop(
            recording, start, law, PVCalibrationSettings.from_config(start)
        ).reduced_chi_square(recording)
        > 3.0
    )
