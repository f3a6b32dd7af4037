"""What is wrong, for the fibre: residual structure by twitch and load against the noise estimated
from the data.

The twitches are written by the independent generator (:mod:`cardiocal.synth.papillary_effects`,
another muscle, a finer discretisation than the stage's). At the truth's base law the residuals are
the synthesized noise (white, of the shipped size); with a hidden preload-dependent relaxation (the
generator's own saturating form in the preload force) they are large, autocorrelated and largest at
the low preload, where the model relaxes earlier than the muscle. One simulation a case: no fits.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from cardiocal.calibrate.papillary_data import read_papillary
from cardiocal.discrepancy.fiber import (
    FiberDiscrepancySettings,
    FiberProblem,
    reclamp_weights,
    twitch_structure,
)
from cardiocal.discrepancy.residuals import diagnose
from cardiocal.synth.papillary_effects import (
    SHORT_SIGNAL,
    PreloadSlowedRelaxation,
    draw_case,
    write_case,
)

SEED = 7


@pytest.fixture(scope="module")
def section(truth):
    return truth["papillary"]


@pytest.fixture(scope="module")
def settings(config):
    return FiberDiscrepancySettings.from_config(config["discrepancy_fiber"])


def residuals_at_truth(case, settings, folder):
    """The case's twitches and the stage's residuals at the truth's base law (no effect)."""
    csv_path, yaml_path = write_case(case, folder)
    problem = FiberProblem(read_papillary(csv_path, yaml_path), case.base_law(), settings)
    base = np.array([p.initial for p in problem.base_parameters])
    return problem, problem.residuals(base, None, np.zeros(0), problem.conditions)


@pytest.fixture(scope="module")
def clean(section, settings, tmp_path_factory):
    return residuals_at_truth(
        draw_case(SEED, section, SHORT_SIGNAL, "none"), settings, tmp_path_factory.mktemp("clean")
    )


@pytest.fixture(scope="module")
def late_case(section):
    return draw_case(SEED, section, SHORT_SIGNAL, "preload_dependent_relaxation")


@pytest.fixture(scope="module")
def late(late_case, settings, tmp_path_factory):
    return residuals_at_truth(late_case, settings, tmp_path_factory.mktemp("late"))


def test_noise_is_estimated_from_the_recordings(section, clean):
    """Second-difference estimate (Gasser et al. 1986) of the synthesized noise, within 10 %."""
    problem, _ = clean
    name = problem.conditions[0]
    assert problem.noise_sd[f"{name} force"] == pytest.approx(
        section["noise"]["force_sd_mn"], rel=0.1
    )
    assert problem.noise_sd[f"{name} length"] == pytest.approx(
        section["noise"]["length_sd_mm"], rel=0.1
    )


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


def test_hidden_relaxation_is_a_structured_misfit_at_the_low_preload(late_case, late):
    """Relaxation later by delay_s s(F_p) at the preload force F_p (s = 1 - F_p^4 / (F_p^4 +
    F_half^4)): the misfit exceeds the noise (chi-square and Ljung-Box), every low-preload twitch
    misfits by more than 5 noise SDs in force or length with a lag-1 autocorrelation above 0.9 (a
    smooth, systematic residual) and relaxes earlier than the muscle by about the extra delay
    delay_s (s(F_low) - s(F_high)) relative to the high preload (within 40 %: the generator also
    slows the release rate), and every high-preload twitch misfits less than the low-preload
    ones."""
    problem, series = late
    diagnostics = diagnose(series, problem.noise_sd, 0)
    assert (
        diagnostics.misfit_exceeds_noise
        and diagnostics.reduced_chi2 > 20
        and diagnostics.lag1_autocorrelation > 0.3
    )
    p = late_case.effect.parameters
    shape = PreloadSlowedRelaxation(
        late_case.base_law().activation,
        p["delay_s"],
        p["rate_slowing"],
        p["half_preload_mn"] * 1e-3,
    )
    low, high = min(problem.data.preloads_n), max(problem.data.preloads_n)
    s_low, s_high = shape.low_preload_fraction(np.array([low, high]))
    rows = twitch_structure(problem, series)
    worst_high = max(
        max(r["length_rms_noise_sds"], r["force_rms_noise_sds"])
        for n, r in rows.items()
        if problem.twitch[n].preload_n == high
    )
    offsets = {
        preload: np.mean(
            [
                r["relaxation_offset_ms"]
                for n, r in rows.items()
                if problem.twitch[n].preload_n == preload
            ]
        )
        for preload in (low, high)
    }
    assert offsets[low] - offsets[high] == pytest.approx(
        -1e3 * p["delay_s"] * (s_low - s_high), rel=0.4
    ), offsets
    for name, row in rows.items():
        if problem.twitch[name].preload_n == low:
            kind = max(("length", "force"), key=lambda k: row[f"{k}_rms_noise_sds"])
            assert (
                row[f"{kind}_rms_noise_sds"] > 5.0 and row[f"{kind}_lag1_autocorrelation"] > 0.9
            ), (name, row)
            assert row[f"{kind}_rms_noise_sds"] > worst_high, (name, row)


def test_reclamp_window_holds_the_samples_on_both_sides_of_the_event():
    """The re-clamp lies in the step ending at the first ISOMETRIC_RELAXATION sample (here
    (0.004, 0.005] s); a 1.6 ms guard about the step's middle 0.0045 s weights out 0.003-0.006 s."""
    time_s = np.arange(10) * 1e-3
    phase = np.array([1, 1, 2, 2, 2, 3, 3, 3, 3, 3])
    assert reclamp_weights(time_s, time_s, phase, 0.0016).tolist() == [1, 1, 1, 0, 0, 0, 0, 1, 1, 1]
    assert (
        reclamp_weights(time_s, time_s, np.ones(10), 0.0016).tolist() == [1] * 10
    )  # isometric: no re-clamp
    assert reclamp_weights(time_s, time_s, phase, 0.0).tolist() == [1] * 10


def test_reclamp_guard_makes_the_chi_square_continuous_in_the_parameters(clean, settings):
    """The recorded force steps at the re-clamp by several mN, at a time that 1 kHz samples do not
    resolve (module docstring of cardiocal.discrepancy.fiber): moving the activation duration by
    +-0.1 % (0.15 ms) moves the event across sample times, and without the guard the chi^2 jumps
    (tens to hundreds off a smooth curve). With the config's guard it is smooth to within 1 (a
    quartic through 41 points): the Jacobian and the fit see the noise, not one sample's side."""
    problem, _ = clean

    def roughness(guard_s: float) -> float:
        guarded = FiberProblem(
            problem.data, problem.law, dataclasses.replace(settings, reclamp_guard_s=guard_s)
        )
        base = np.array([p.initial for p in guarded.base_parameters])
        j = [p.name for p in guarded.base_parameters].index("activation.duration_s")
        scale = np.linspace(-1e-3, 1e-3, 41)
        rows = [
            (np.where(np.arange(base.size) == j, base[j] * (1 + s), base), np.zeros(0))
            for s in scale
        ]
        chi2 = np.array(
            [
                sum(float(np.sum((r / guarded.noise_sd[n]) ** 2)) for n, r in series.items())
                for series in guarded.residuals_batch(rows, None, guarded.conditions)
            ]
        )
        return float(np.abs(chi2 - np.polyval(np.polyfit(scale, chi2, 4), scale)).max())

    assert settings.reclamp_guard_s > 0
    assert roughness(0.0) > 20.0
    assert roughness(settings.reclamp_guard_s) < 1.0
