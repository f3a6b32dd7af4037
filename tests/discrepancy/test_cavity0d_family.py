"""The 0D discrepancy family: its candidates are nested in the baseline, its conditions, folds and
witnesses partition the recording, and its settings fail with one line naming the key."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from cardiocal.calibrate.cavity import initial_values
from cardiocal.calibrate.pv_data import read_pv_loop
from cardiocal.discrepancy.cavity0d import (
    CavityDiscrepancySettings,
    CavityProblem,
    cavity_candidates,
)
from cardiocal.errors import InputError
from cardiocal.muscle.config import law_from_config


@pytest.fixture(scope="module")
def problem(config, repo_root):
    recording = read_pv_loop(
        repo_root / "data/raw/pv/loop.csv", repo_root / "data/raw/pv/subject.yaml"
    )
    section = config["cavity0d"]
    settings = CavityDiscrepancySettings.from_config(
        config["discrepancy_cavity0d"], section, "config"
    )
    law = law_from_config(config["fiber"]["law"])
    return CavityProblem(recording, section, law, initial_values(section, recording), settings)


def test_every_candidate_at_zero_is_the_baseline(problem):
    """Nested: each candidate's parameter at 0 gives the baseline's residuals exactly, and a small
    positive value changes them (the candidate acts on the model)."""
    base = np.array([p.initial for p in problem.base_parameters])
    baseline = problem.residuals(base, None, np.zeros(0), problem.conditions)
    for name, candidate in problem.candidates.items():
        at_zero = problem.residuals(base, candidate, np.zeros(candidate.size), problem.conditions)
        assert at_zero.keys() == baseline.keys()
        for key in baseline:
            np.testing.assert_array_equal(at_zero[key], baseline[key], err_msg=name)
        first = np.zeros(candidate.size)
        first[0] = candidate.parameters[0].typical
        moved = problem.residuals(base, candidate, first, problem.conditions)
        change = max(float(np.max(np.abs(moved[key] - baseline[key]))) for key in baseline)
        assert change > 0.3 * min(problem.noise_sd.values()), name


def test_conditions_folds_and_witnesses_partition_the_recording(problem):
    """Every sample is in exactly one series; a beat's series are its windows' pressure and volume;
    the folds hold out every other beat, each beat once; the witnesses are the cycle's windows."""
    samples = np.concatenate([k for windows in problem.indices.values() for k in windows.values()])
    assert np.array_equal(np.sort(samples), np.arange(problem.recording.time_s.size))
    assert len(problem.conditions) >= problem.recording.beats
    tested = [c for _, test in problem.folds for c in test]
    assert sorted(tested) == sorted(problem.conditions)
    for train, test in problem.folds:
        assert not set(train) & set(test) and set(train) | set(test) == set(problem.conditions)
    windows = {problem.witness(name) for name in problem.noise_sd}
    assert windows == {f"w{k}" for k in range(problem.settings.witness_windows)}
    tau = problem.recording.beat_time_s()
    for c, by_window in problem.indices.items():
        for w, k in by_window.items():
            low, high = problem.window_edges_s[int(w[1:])], problem.window_edges_s[int(w[1:]) + 1]
            assert np.all((tau[k] >= low) & (tau[k] < high + 1e-12)), (c, w)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (
            lambda d, c: d.update(candidates=["pericardial_restraint", "septal_shift"]),
            r"discrepancy_cavity0d.candidates: expected a non-empty list of distinct names",
        ),
        (
            lambda d, c: d.update(base_parameters=["sigma0_pa", "heart_rate"]),
            (
                r"discrepancy_cavity0d.base_parameters: 'heart_rate' is not a parameter of the "
                r"PV-loop calibration"
            ),
        ),
        (
            lambda d, c: (
                d.update(base_parameters=["parallel_conductance_m3"])
                or c["calibration"]["bounds"].pop("parallel_conductance_m3")
            ),
            r"cavity0d.calibration.bounds: no bounds for 'parallel_conductance_m3'",
        ),
        (
            lambda d, c: d.update(candidate_bounds={"viscous_wall": [10.0, 100.0]}),
            r"discrepancy_cavity0d.candidate_bounds.viscous_wall: bounds must contain 0",
        ),
        (
            lambda d, c: d.update(witness_windows=2),
            r"discrepancy_cavity0d.witness_windows: at least 3 windows",
        ),
    ],
)
def test_bad_settings_are_one_line_errors(config, change, message):
    section, cavity = (
        copy.deepcopy(config["discrepancy_cavity0d"]),
        copy.deepcopy(config["cavity0d"]),
    )
    change(section, cavity)
    with pytest.raises(InputError, match=message) as error:
        CavityDiscrepancySettings.from_config(section, cavity, "config/config.yaml")
    assert str(error.value).startswith("config/config.yaml: ") and "\n" not in str(error.value)


def test_the_registry_holds_each_candidate_once_with_the_baseline_inside_its_bounds():
    candidates = cavity_candidates()
    assert set(candidates) == {"pericardial_restraint", "mitral_regurgitation", "viscous_wall"}
    for candidate in candidates.values():
        parameter = candidate.parameters[0]  # the candidate's strength, one-sided from 0
        assert parameter.lower == 0.0 < parameter.typical < parameter.upper and parameter.units
    (_, shift) = candidates["pericardial_restraint"].parameters
    assert shift.lower < shift.initial == 0.0 < shift.upper


def test_a_restraint_at_zero_stiffness_is_the_baseline_whatever_its_free_volume(problem):
    """The free-volume shift acts only through the stiffness: with none, any shift is the baseline;
    with one, a smaller free volume restrains the filling more (a larger misfit change)."""
    base = np.array([p.initial for p in problem.base_parameters])
    baseline = problem.residuals(base, None, np.zeros(0), problem.conditions)
    restraint = problem.candidates["pericardial_restraint"]
    shifted = problem.residuals(base, restraint, np.array([0.0, -0.3]), problem.conditions)
    assert all(np.array_equal(shifted[k], baseline[k]) for k in baseline)

    def change(shift):
        moved = problem.residuals(base, restraint, np.array([500.0, shift]), problem.conditions)
        return sum(float(np.sum((moved[k] - baseline[k]) ** 2)) for k in baseline)

    assert change(-0.2) > change(0.0) > 0.0


def test_the_discovery_library_holds_each_channels_terms_on_its_own_series(problem):
    """Each series carries its own channel's six terms (the other channel's columns are zero); the
    signal term is the model trace (data + residual) less its recording mean, and the atrial terms
    repeat with the beat."""
    from cardiocal.discrepancy.cavity0d import ML_PER_M3, discovery_library

    residual = {
        name: np.full(problem.indices[name.rsplit(" ", 2)[0]][name.split(" ")[2]].size, 0.5)
        for name in problem.noise_sd
    }
    library = discovery_library(problem, residual)
    names = [term.name for term in library.terms]
    assert len(names) == 12 and names[0] == "pressure: signal" and names[6] == "volume: signal"
    volume = ML_PER_M3 * problem.recording.volume_m3 + 0.5
    for name, block in library.values.items():
        k = problem.indices[name.rsplit(" ", 2)[0]][name.split(" ")[2]]
        own, other = (
            (slice(0, 6), slice(6, 12))
            if name.endswith("pressure")
            else (slice(6, 12), slice(0, 6))
        )
        assert np.all(block[:, other] == 0.0) and np.any(block[:, own] != 0.0)
        if name.endswith("volume"):
            np.testing.assert_allclose(block[:, 6], volume[k] - volume.mean())
        assert library.condition[name] == name.rsplit(" ", 2)[0]
    atrial = np.empty(problem.recording.time_s.size)
    for name, block in library.values.items():
        if name.endswith("pressure"):
            atrial[problem.indices[name.rsplit(" ", 2)[0]][name.split(" ")[2]]] = block[:, 4]
    beat = int(round(problem.recording.period_s / np.median(np.diff(problem.recording.time_s))))
    np.testing.assert_allclose(atrial[beat:], atrial[:-beat], atol=1e-9 * np.abs(atrial).max())
    assert np.ptp(atrial) > 0
