"""What is wrong, for the fibre: residual structure by twitch and load against the noise estimated from the data.

At the truth's law the residuals of seeded twitches are the synthesized noise (white, of the shipped
size); with a hidden preload-dependent relaxation they are large, autocorrelated and confined to the
low preload, where the model relaxes earlier than the muscle by delay (e_ref - e_p). One simulation
a case: no fits.
"""

from __future__ import annotations

import numpy as np
import pytest

from cardiocal.calibrate.papillary_data import read_papillary
from cardiocal.discrepancy.fiber import FiberDiscrepancySettings, FiberProblem, twitch_structure
from cardiocal.discrepancy.residuals import diagnose
from cardiocal.reduced.fiber1d import passive_stretch
from cardiocal.synth.papillary_effects import TEST_SIGNAL, HiddenEffect, synthesize_case, truth_base_law

DELAY_S_PER_STRAIN = 0.15


@pytest.fixture(scope="module")
def section(truth):
    return truth["papillary"]


@pytest.fixture(scope="module")
def settings(config):
    return FiberDiscrepancySettings.from_config(config["discrepancy_fiber"])


def residuals_at_truth(section, settings, folder, effect):
    _, (csv_path, yaml_path) = synthesize_case(section, folder, 7, effect, **TEST_SIGNAL)
    problem = FiberProblem(read_papillary(csv_path, yaml_path), truth_base_law(section), settings)
    base = np.array([p.initial for p in problem.base_parameters])
    return problem, problem.residuals(base, None, np.zeros(0), problem.conditions)


@pytest.fixture(scope="module")
def clean(section, settings, tmp_path_factory):
    return residuals_at_truth(section, settings, tmp_path_factory.mktemp("clean"), HiddenEffect(None, None, 0.0))


@pytest.fixture(scope="module")
def late(section, settings, tmp_path_factory):
    effect = HiddenEffect("preload_dependent_relaxation", "delay_s_per_strain", DELAY_S_PER_STRAIN)
    return residuals_at_truth(section, settings, tmp_path_factory.mktemp("late"), effect)


def test_noise_is_estimated_from_the_recordings(section, clean):
    """Second-difference estimate (Gasser et al. 1986) of the synthesized noise, within 10 %."""
    problem, _ = clean
    name = problem.conditions[0]
    assert problem.noise_sd[f"{name} force"] == pytest.approx(section["noise"]["force_sd_mn"], rel=0.1)
    assert problem.noise_sd[f"{name} length"] == pytest.approx(section["noise"]["length_sd_mm"], rel=0.1)


def test_residuals_at_the_truth_are_the_noise(clean):
    """Every twitch's residuals are of the noise's size (RMS 1 +- 0.15 noise SDs) and white (lag-1
    autocorrelation within 4/sqrt(n) of 0; Ljung-Box p > 0.01); the reduced chi-square is 1 up to
    the uncertainty of the estimated noise SD and the stage's coarser time step."""
    problem, series = clean
    diagnostics = diagnose(series, problem.noise_sd, 0)
    assert 0.9 < diagnostics.reduced_chi2 < 1.15
    assert diagnostics.ljung_box_p_value > 0.01
    for name, row in twitch_structure(problem, series).items():
        n = series[f"{name} force"].size
        for kind in ("length", "force"):
            assert row[f"{kind}_rms_noise_sds"] == pytest.approx(1.0, abs=0.15), (name, kind, row)
            assert abs(row[f"{kind}_lag1_autocorrelation"]) < 4.0 / np.sqrt(n), (name, kind, row)
        assert abs(row["relaxation_offset_ms"]) < 2.0, (name, row)


def test_hidden_relaxation_is_a_structured_misfit_at_the_low_preload(section, settings, late):
    """With relaxation later by delay (e_ref - e_p): the misfit exceeds the noise (chi-square and
    Ljung-Box), every low-preload twitch misfits by more than 5 noise SDs in force or length with a
    lag-1 autocorrelation above 0.9 (a smooth, systematic residual), the high-preload twitches stay
    within 1.2 noise SDs, and the model relaxes earlier than the muscle at the low preload by
    delay (e_ref - e_p) (within 15 %)."""
    problem, series = late
    diagnostics = diagnose(series, problem.noise_sd, 0)
    assert diagnostics.misfit_exceeds_noise and diagnostics.reduced_chi2 > 50 and diagnostics.lag1_autocorrelation > 0.3
    data = problem.data
    strain = 0.5 * (passive_stretch(truth_base_law(section), problem.fiber, np.array(data.preloads_n)) ** 2 - 1.0)
    low = min(data.preloads_n)
    expected_ms = -1e3 * DELAY_S_PER_STRAIN * (settings.reference_strain - strain[list(data.preloads_n).index(low)])
    for name, row in twitch_structure(problem, series).items():
        if problem.twitch[name].preload_n == low:
            kind = max(("length", "force"), key=lambda k: row[f"{k}_rms_noise_sds"])
            assert row[f"{kind}_rms_noise_sds"] > 5.0 and row[f"{kind}_lag1_autocorrelation"] > 0.9, (name, row)
            assert row["relaxation_offset_ms"] == pytest.approx(expected_ms, rel=0.15), (name, row)
        else:
            assert max(row["length_rms_noise_sds"], row["force_rms_noise_sds"]) < 1.2, (name, row)
