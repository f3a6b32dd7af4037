"""The calibration tests, from the data, whether a parameter it holds fixed must be freed.

Twitches of another muscle (a series element 2.5 times softer than the config's initial value):
the score test flags series.Es_pa, freeing it removes the excess misfit with the same value at
both preloads, and the freed value is the truth within 3 standard errors. Twitches of a model
that is wrong elsewhere (relaxation delayed at the low preload; a series element softer at one
preload only) make the score tests significant, and nothing is freed.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from cardiocal.calibrate.fiber import (
    CalibrationSettings,
    PreloadSplitResiduals,
    TwitchResiduals,
    calibrate,
    free_if_warranted,
    refine,
)
from cardiocal.calibrate.papillary_data import read_papillary
from cardiocal.muscle import TwitchActivation, get_parameter, law_from_config, with_parameters
from cardiocal.synth.papillary import PreloadDelayedActivation

from .conftest import baseline_law, write_twitches
from .test_calibration import synthetic_rows, synthetic_twitches

SOFT_SERIES_PA = 2.0e6
#: free parameters of the small joint fits (the rest are at the truth): a Jacobian is one batched
#: simulation of (p + 1) x 6 twitches, which keeps each case within a minute on one core
SMALL_JOINT = (
    "crossbridge.k0_pa",
    "crossbridge.sigma0_pa",
    "activation.k_atp_per_s",
    "activation.k_rs_per_s",
    "activation.duration_s",
)
SMALL_PROBE = ("passive.eta_pa_s", "series.Es_pa", "series.mu_pa_s")


def small_settings(config, **changes) -> CalibrationSettings:
    settings = CalibrationSettings.from_config(config["fiber"])
    return dataclasses.replace(settings, joint=SMALL_JOINT, probe=SMALL_PROBE, **changes)


def held_at_config_values(law, config):
    """``law`` with the fixed parameters at the config's initial values (what the calibration
    holds)."""
    initial = law_from_config(config["fiber"]["law"])
    return with_parameters(law, {name: float(get_parameter(initial, name)) for name in SMALL_PROBE})


def joint_then_freeing(tmp_path, config, truth, model=None, **changes):
    """Twitches of ``truth`` (a law, or {preload_mn: law}); the joint fit of ``model`` (default:
    the truth) with the fixed parameters at the config's values, then the forward selection."""
    laws = truth if isinstance(truth, dict) else {3.0: truth, 10.0: truth}
    rows = [
        row
        for k, (preload, law) in enumerate(sorted(laws.items()))
        for row in synthetic_rows(law, [preload], [0.3, 0.6], duration_s=0.3, seed=7 + k)
    ]
    data = read_papillary(*write_twitches(tmp_path, rows))
    settings = small_settings(config, **changes)
    law, joint, residuals = refine(
        held_at_config_values(truth if model is None else model, config),
        data,
        settings.joint,
        settings,
    )
    return data, joint, free_if_warranted(law, data, settings, joint, residuals)


def test_split_residuals_give_each_preload_its_own_value(tmp_path, config):
    """PreloadSplitResiduals: the last parameter takes the value of its preload's column."""
    data = read_papillary(
        *synthetic_twitches(tmp_path, baseline_law(), [3.0, 10.0], [0.5], duration_s=0.06)
    )
    settings = small_settings(config)
    names = ("crossbridge.sigma0_pa", "series.Es_pa")
    split = PreloadSplitResiduals(data, baseline_law(), names, settings)
    common = TwitchResiduals(data, baseline_law(), names, settings)
    assert np.allclose(data.preloads_n, [3e-3, 10e-3])  # the split columns: Es at 3 mN, Es at 10 mN
    rows = split(np.array([[2.5e4, 2.0e6, 5.0e6], [2.5e4, 5.0e6, 2.0e6]]))
    by_es = common(np.array([[2.5e4, 2.0e6], [2.5e4, 5.0e6]]))
    sizes = [2 * t.time_s.size for t in data.twitches]
    edges = np.cumsum([0] + sizes)
    for k, twitch in enumerate(data.twitches):
        part = slice(edges[k], edges[k + 1])
        soft_first = twitch.preload_n == data.preloads_n[0]
        assert np.array_equal(rows[0, part], by_es[0 if soft_first else 1, part])
        assert np.array_equal(rows[1, part], by_es[1 if soft_first else 0, part])
    assert not np.allclose(by_es[0], by_es[1])  # Es matters to these twitches


def test_a_softer_series_element_is_freed_and_recovered(tmp_path, config):
    truth = with_parameters(baseline_law(), {"series.Es_pa": SOFT_SERIES_PA})
    data, before, (law, joint, residuals, probe, held_fixed) = joint_then_freeing(
        tmp_path, config, truth
    )
    assert (
        before.residual_sd > 1.1
    )  # held at 5 MPa, the series element leaves misfit over the noise
    tests = {t.name: t for t in held_fixed}
    es = tests["series.Es_pa"]
    assert es.freed and es.step == 1 and es.p_value < 1e-10
    assert es.misfit_reduction > 0.9 and es.preload_consistency > 0.9
    assert all(abs(v / SOFT_SERIES_PA - 1.0) < 0.1 for v in es.preload_values.values()) and set(
        es.preload_values
    ) == {"3", "10"}
    k = joint.names.index("series.Es_pa")
    assert abs(joint.value[k] - SOFT_SERIES_PA) < 3.0 * joint.standard_error[k], (
        joint.value[k],
        joint.standard_error[k],
    )
    assert es.value == pytest.approx(joint.value[k]) and es.initial_value == 5.0e6
    assert joint.residual_sd < 1.05, joint.residual_sd  # at the noise once freed
    for name in ("passive.eta_pa_s", "series.mu_pa_s"):
        assert (
            not tests[name].freed
            and tests[name].step == 2
            and float(get_parameter(law, name)) == 100.0
        )
    assert probe.names == joint.names + ("passive.eta_pa_s", "series.mu_pa_s")


def test_relaxation_delayed_at_the_low_preload_frees_nothing(tmp_path, config):
    """An effect outside the model (the shipped phantom's: relaxation later at the lower preload
    strain, 0.12 s per unit strain below 0.4): every score test is significant, but no fixed
    parameter explains more than a few per cent of the misfit, so none is freed."""
    model = baseline_law()
    delayed = PreloadDelayedActivation(
        **{f.name: getattr(model.activation, f.name) for f in dataclasses.fields(TwitchActivation)},
        reference_strain=0.4,
        delay_s_per_strain=0.12,
    )
    truth = dataclasses.replace(model, activation=delayed)
    _, before, (law, joint, _, _, held_fixed) = joint_then_freeing(tmp_path, config, truth, model)
    assert before.residual_sd > 5.0  # the model misses the data far beyond the noise
    assert joint is before and law.series.Es_pa == 5.0e6
    for test in held_fixed:
        assert test.p_value < test.p_threshold, test  # the score test alone would free every one
        assert not test.freed and test.predicted_reduction < 0.05 and test.refitted_value is None, (
            test
        )


@pytest.mark.slow
def test_a_series_element_softer_at_one_preload_is_not_freed(tmp_path, config):
    """Es = 2 MPa at the low preload and 5 MPa at the high one (not a parameter of the model):
    freeing Es cuts the misfit, but fitted per preload it takes the two values, so the
    consistency condition keeps it fixed (the share condition is lowered here so that the
    consistency decides)."""
    soft = with_parameters(baseline_law(), {"series.Es_pa": SOFT_SERIES_PA})
    _, before, (law, joint, _, _, held_fixed) = joint_then_freeing(
        tmp_path,
        config,
        {3.0: soft, 10.0: baseline_law()},
        baseline_law(),
        min_excess_reduction=0.3,
    )
    es = {t.name: t for t in held_fixed}["series.Es_pa"]
    assert before.residual_sd > 1.5 and es.p_value < 1e-10
    assert 0.3 < es.misfit_reduction < 0.6 and es.preload_consistency < 0.6, es
    assert (
        abs(es.preload_values["3"] / SOFT_SERIES_PA - 1.0) < 0.2
        and abs(es.preload_values["10"] / 5.0e6 - 1.0) < 0.2
    ), es.preload_values
    assert not es.freed and joint is before and law.series.Es_pa == 5.0e6


@pytest.mark.slow
def test_the_full_calibration_frees_a_softer_series_element(tmp_path, config):
    """The whole sequence with the config's settings on twitches of a muscle with Es = 2 MPa:
    Es is freed and recovered, the misfit is at the noise, nothing else is freed."""
    truth = with_parameters(baseline_law(), {"series.Es_pa": SOFT_SERIES_PA})
    data = read_papillary(
        *synthetic_twitches(tmp_path, truth, [3.0, 10.0], [0.3, 0.6], duration_s=0.3)
    )
    result = calibrate(
        data,
        law_from_config(config["fiber"]["law"]),
        CalibrationSettings.from_config(config["fiber"]),
    )
    assert result.freed == ("series.Es_pa",)
    k = result.joint.names.index("series.Es_pa")
    assert abs(result.joint.value[k] - SOFT_SERIES_PA) < 3.0 * result.joint.standard_error[k]
    assert result.joint.residual_sd < 1.05
    assert result.stages["joint"]["residual_sd"] > 1.1
