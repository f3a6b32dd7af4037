"""The fibre discrepancy family: nested extensions, folds, and the stage's output on a known case.

The data of these tests are twitches of a seeded muscle with nothing hidden
(:mod:`cardiocal.synth.papillary_effects`, read back with the project's reader), with the config's
initial law handed to the stage; and an *identifiability* case (``injected_case``): the
shipped truth's law with the stage's own preload-dependent relaxation candidate injected, the truth
law handed to the stage, which tests what the stage reports when its model class holds the truth
(not discovery: the hidden effects written independently are
tests/discrepancy/test_fiber_hidden.py). Both come from tests/discrepancy/hidden_fiber.py.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

from cardiocal.calibrate.papillary_data import read_papillary
from cardiocal.discrepancy.fiber import (
    FiberDiscrepancySettings,
    FiberProblem,
    analyse_fiber,
    family_fold_numbers,
    fiber_candidates,
    heldout_folds,
    interleaved_folds,
    relaxation_time_s,
)
from cardiocal.errors import InputError
from cardiocal.io import Meta, write_json
from cardiocal.muscle.config import law_from_config
from cardiocal.muscle.extensions import (
    LengthDependentActivation,
    NonlinearSeriesElement,
    TransducerLag,
)
from cardiocal.muscle.laws import TwitchContext
from cardiocal.reduced.fiber1d import Fiber, Protocol, simulate_twitches
from cardiocal.synth.papillary_effects import SHORT_SIGNAL, draw_case, write_case

spec = importlib.util.spec_from_file_location(
    "hidden_fiber", Path(__file__).with_name("hidden_fiber.py")
)
hidden_fiber = importlib.util.module_from_spec(spec)
spec.loader.exec_module(hidden_fiber)


@pytest.fixture(scope="module")
def section(truth):
    return truth["papillary"]


@pytest.fixture(scope="module")
def settings(config):
    settings = FiberDiscrepancySettings.from_config(config["discrepancy_fiber"])
    return dataclasses.replace(
        settings, selection=dataclasses.replace(settings.selection, bootstrap_samples=500)
    )


@pytest.fixture(scope="module")
def quick_settings(settings):
    """The default suite's budget: only the activation and relaxation parameters are refitted (the
    law handed over is the truth's, so the others are right), the two best-scoring candidates are
    fitted from one start; the slow cases use the shipped settings."""
    quick = {
        name: bounds
        for name, bounds in settings.base_parameters.items()
        if name.startswith(("activation.", "relaxation."))
    }
    selection = dataclasses.replace(settings.selection, fit_top=2, extra_starts=0)
    return dataclasses.replace(settings, base_parameters=quick, selection=selection)


@pytest.fixture(scope="module")
def small_case(section, tmp_path_factory):
    """A seeded muscle with nothing hidden, two preloads, an isometric and three afterloaded
    twitches each."""
    csv_path, yaml_path = write_case(
        draw_case(0, section, SHORT_SIGNAL, "none"), tmp_path_factory.mktemp("none")
    )
    return read_papillary(csv_path, yaml_path)


def test_lag_is_the_exact_first_order_response_to_a_ramp():
    time_s = np.linspace(0.0, 0.1, 101)
    ramp = np.clip(time_s - 0.02, 0.0, None)
    lag = 0.005
    exact = ramp - lag * (1.0 - np.exp(-ramp / lag))
    recorded = TransducerLag(np.array([lag, 0.0])).record(time_s, np.stack([ramp, ramp]))
    assert np.max(np.abs(recorded[0] - exact)) < 1e-14
    assert np.array_equal(recorded[1], ramp)


def test_nonlinear_series_stress_derives_from_its_energy():
    element = NonlinearSeriesElement(5.0e6, 100.0, stiffening=np.array([80.0]))
    e, ec, h = np.array([[0.31]]), np.array([[0.30]]), 1e-7
    S, S_e, S_ec = element.stress(e, ec)
    assert S == pytest.approx(
        -(element.energy(e, ec + h) - element.energy(e, ec - h)) / (2 * h), rel=1e-7
    )
    assert S_e == pytest.approx(
        (element.stress(e + h, ec)[0] - element.stress(e - h, ec)[0]) / (2 * h), rel=1e-6
    )
    assert S_ec == pytest.approx(
        (element.stress(e, ec + h)[0] - element.stress(e, ec - h)[0]) / (2 * h), rel=1e-6
    )
    es = (0.31 - 0.30) / 1.6
    assert S / NonlinearSeriesElement(5.0e6, 100.0).stress(e, ec)[0] == pytest.approx(
        1.0 + 80.0 * es, rel=1e-12
    )


def test_length_dependent_binding_rate_derivative():
    activation = LengthDependentActivation(25.0, 18.0, 0.012, 0.13, sensitivity=np.array([2.5]))
    context = TwitchContext(np.array([0.01]), np.array([np.inf]), np.array([0.3]))
    t, ec, h = np.array([0.05]), np.array([[0.33]]), 1e-7
    u_plus, _, du_plus, _ = activation.rates(t, context, ec)
    numeric = (
        activation.rates(t, context, ec + h)[0] - activation.rates(t, context, ec - h)[0]
    ) / (2 * h)
    assert du_plus == pytest.approx(numeric, rel=1e-6)
    assert u_plus == pytest.approx(25.0 * np.exp(2.5 * (0.33 - 0.4)), rel=1e-6)


def test_every_candidate_at_zero_is_the_baseline(small_case, config, settings):
    """The four fibre candidates, nested: at zero each gives the baseline's residuals
    exactly, away from zero it moves them by more than a noise SD."""
    problem = FiberProblem(small_case, law_from_config(config["fiber"]["law"]), settings)
    assert set(problem.candidates) == {
        "preload_dependent_relaxation",
        "series_elastic_nonlinearity",
        "transducer_lag",
        "length_dependent_activation",
    }
    base = np.array([p.initial for p in problem.base_parameters])
    baseline = problem.residuals(base, None, np.zeros(0), problem.conditions)
    for candidate in problem.candidates.values():
        extended = problem.residuals(base, candidate, np.zeros(candidate.size), problem.conditions)
        for name, series in baseline.items():
            assert np.array_equal(series, extended[name]), (candidate.name, name)
        moved = problem.residuals(
            base,
            candidate,
            np.full(candidate.size, 50 * candidate.parameters[0].typical),
            problem.conditions,
        )
        assert (
            max(np.max(np.abs(moved[n] - baseline[n]) / problem.noise_sd[n]) for n in baseline)
            > 1.0
        ), candidate.name


def test_preload_dependent_relaxation_delays_the_low_preload_only(section):
    """With d(e_p) = d + delay (e_ref - e_p) the isometric relaxation of the low preload is later by
    about delay (e_ref - e_p) (within 25 %: the force decays from a slightly different state); the
    high preload (e_p ~ e_ref) is nearly unchanged."""
    delay = 0.15
    law = law_from_config(section["law"])
    candidate = fiber_candidates()["preload_dependent_relaxation"]
    specimen = section["specimen"]
    fiber = Fiber(specimen["length_mm"] * 1e-3, specimen["radius_mm"] * 1e-3, 1, 1000.0)
    protocol = Protocol(
        np.array([section["preloads_mn"][name] * 1e-3 for name in ("high", "low")]),
        np.full(2, np.inf),
        0.4,
        1e-3,
    )
    base = simulate_twitches(law, fiber, protocol)
    late = simulate_twitches(
        candidate.extend_law(law, {"delay_s_per_strain": np.full(2, delay)}), fiber, protocol
    )
    strain = base.preload_strain
    assert strain[0] > strain[1] + 0.2  # high and low preload
    for b in range(2):
        shift = relaxation_time_s(base.time_s, late.force_n[b], True) - relaxation_time_s(
            base.time_s, base.force_n[b], True
        )
        expected = delay * (0.4 - strain[b])
        assert shift == pytest.approx(expected, abs=0.25 * abs(expected) + 1e-3)


def test_folds_predict_afterloads_at_both_preloads(small_case):
    folds = interleaved_folds(small_case, 2)
    tested = [name for _, test in folds for name in test]
    loaded = [n for n in tested if not n.endswith("isometric")]
    assert sorted(tested) == sorted(loaded)  # isometric twitches always train
    assert len(tested) == len(set(tested)) == 6  # every afterloaded twitch predicted once
    for train, test in folds:
        assert {n.split("/")[0] for n in test} == {"10 mN", "3 mN"}
        assert not set(train) & set(test)


def test_heldout_pools_the_afterload_and_the_preload_folds(small_case, settings, config):
    """The shipped folds: two interleaved afterload groups (both preloads each), then one preload's
    afterloaded twitches from the other's; the isometric twitches always train."""
    folds = heldout_folds(small_case, settings)
    assert folds[:2] == interleaved_folds(small_case, 2)
    assert [sorted({n.split("/")[0] for n in test}) for _, test in folds[2:]] == [
        ["3 mN"],
        ["10 mN"],
    ]
    for train, test in folds:
        assert not any(n.endswith("isometric") for n in test) and not set(train) & set(test)
    assert heldout_folds(small_case, settings, ("preload",)) == folds[2:]
    # where each family sits among the pooled folds: its held-out series are sliced from there
    numbers = family_fold_numbers(small_case, settings)
    assert numbers == {"afterload": range(0, 2), "preload": range(2, 4)}
    assert [folds[i] for i in numbers["preload"]] == list(
        heldout_folds(small_case, settings, ("preload",))
    )
    with pytest.raises(InputError, match="discrepancy_fiber.heldout_folds"):
        FiberDiscrepancySettings.from_config(
            {**config["discrepancy_fiber"], "heldout_folds": ["afterload", "other_case"]},
            "config/config.yaml",
        )


def test_bounds_must_contain_the_baseline():
    with pytest.raises(InputError, match="transducer_lag"):
        fiber_candidates({"transducer_lag": (0.001, 0.02)})
    with pytest.raises(InputError, match="unknown candidate"):
        fiber_candidates({"base_compliance": (0.0, 1.0)})


#: the identifiability case's injected delay (s per unit preload strain)
INJECTED_DELAY_S_PER_STRAIN = 0.15


@pytest.fixture(scope="module")
def identifiability(section, quick_settings, tmp_path_factory):
    """The identifiability case (``hidden_fiber.injected_case``) through the stage, once."""
    data, law = hidden_fiber.injected_case(
        section,
        tmp_path_factory.mktemp("injected"),
        "preload_dependent_relaxation",
        INJECTED_DELAY_S_PER_STRAIN,
    )
    return analyse_fiber(data, law, quick_settings)


def test_stage_output_holds_what_the_issue_asks(identifiability, tmp_path):
    """The JSON of the stage on the identifiability case (the candidate injected): verdict named,
    every candidate ranked with its score, held-out RMSE and criteria, the extension's parameter
    with its standard error and units, within 3 of them of the injected delay, the prediction of
    the other preload gaining too, what the extension changes in the other parameters (each
    listed shift beyond 3 combined standard errors), the residual structure of
    every twitch before and after, and the quotable sentence."""
    result = identifiability
    path = tmp_path / "fiber.json"
    write_json(path, result.as_dict(), Meta(params={}))
    payload = json.loads(path.read_text())
    # the model class holds the truth: the extension explains the misfit down to the noise
    assert payload["verdict"] == "named" and payload["cause"] == "preload_dependent_relaxation", (
        payload["verdict"],
        payload["remaining_misfit"],
    )
    ranked = {entry["name"]: entry for entry in payload["ranking"]}
    assert set(ranked) == {*fiber_candidates(), "baseline"}
    for name, entry in ranked.items():
        assert np.isfinite(entry["score"]) and ("heldout_rmse" in entry) == entry["fitted"], entry
        if entry["fitted"] and name != "baseline":
            assert {"lrt_p_value", "aic", "bic", "delta_chi2", "heldout_gain_percent"} <= set(
                entry
            ), entry
    assert payload["extended_heldout_rmse"] < payload["baseline_heldout_rmse"]
    # the gain is beyond the fitted parameters' error, the measure of the misfit tests
    before, after = (
        payload["baseline_misfit"]["adjusted_rms_noise_sds"],
        payload["remaining_misfit"]["adjusted_rms_noise_sds"],
    )
    assert payload["gain_percent"] == pytest.approx(100 * (1 - after / before))
    low, high = payload["gain_ci95"]
    assert 0 < low <= payload["gain_percent"] <= high
    (parameter,) = payload["extension_parameters"]
    assert (
        parameter["name"] == "delay_s_per_strain"
        and parameter["units"] == "s"
        and parameter["standard_error"] > 0
    )
    assert (
        abs(parameter["value"] - INJECTED_DELAY_S_PER_STRAIN) < 3 * parameter["standard_error"]
    ), parameter
    other = payload["heldout_by_family"]["preload"]
    assert [len({n.split("/")[0] for n in fold["test"]}) for fold in other["folds"]] == [1, 1]
    assert (
        other["extended_heldout_rmse"] < other["baseline_heldout_rmse"]
        and other["gain_ci95"][0] > 0
    )
    # what the extension changes: every listed base parameter moved by more than 3 combined SEs
    assert all(
        abs(row["shift_sds"]) > 3
        for row in payload["parameter_changes"]
        if row["shift_sds"] is not None
    )
    assert len(payload["twitches"]) == len(result.problem.conditions)
    for row in payload["twitches"]:
        assert {
            "force_rms_noise_sds_before",
            "force_rms_noise_sds_after",
            "length_lag1_autocorrelation_before",
            "relaxation_offset_ms_after",
        } <= set(row)
    sentence = payload["sentence"]
    assert (
        "3 mN preload the model relaxes" in sentence
        and "earlier than the muscle" in sentence
        and "preload dependent relaxation explains" in sentence
    )
    assert (
        f"cuts the held-out error beyond the parameters' error by {payload['gain_percent']:.0f} %"
        in sentence
        and "other preload" in sentence
    )
    changes = payload["parameter_changes"]
    assert (
        (f"once it is modelled, {changes[0]['name']} moves from" in sentence)
        if changes
        else ("once it is modelled" not in sentence)
    )
    # the shifts are judged with the stated errors (twitches as witnesses), not the noise-only ones
    stated = {p["name"]: p["model_error_standard_error"] for p in payload["baseline_parameters"]}
    assert all(row["baseline_se"] == stated[row["name"]] for row in payload["base_parameter_shift"])
    assert payload["uncertainty_method"].startswith(
        f"cluster-robust over {len(result.problem.conditions)} twitches"
    )


@pytest.fixture(scope="module")
def shipped(repo_root, config):
    """The shipped twitches calibrated and analysed as the workflow does (the config's settings)."""
    from cardiocal.calibrate.fiber import CalibrationSettings, calibrate

    folder = repo_root / "data" / "raw" / "papillary"
    data = read_papillary(folder / "twitches.csv", folder / "specimen.yaml")
    calibrated = calibrate(
        data,
        law_from_config(config["fiber"]["law"]),
        CalibrationSettings.from_config(config["fiber"]),
    ).law
    return analyse_fiber(
        data, calibrated, FiberDiscrepancySettings.from_config(config["discrepancy_fiber"])
    )


@pytest.mark.slow
def test_shipped_data_name_the_papers_effect(shipped, section):
    """The shipped twitches (truth: relaxation later at low preload, d + 0.12 s max(0.4 - e_p, 0)):
    the stage names preload-dependent relaxation (verdict named or partial) with the truth's
    delay. With two preloads the truth equals the linear candidate with
    delay = 0.12 (0.4 - e_low) / (e_high - e_low) (d absorbs the rest)."""
    from cardiocal.synth.papillary import simulate_truth

    result = shipped
    a = result.analysis
    assert (a.verdict, a.cause) in (
        ("named", "preload_dependent_relaxation"),
        ("partial", "preload_dependent_relaxation"),
    ), a.ranking
    protocol, simulation, _ = simulate_truth({"papillary": section})
    high, low = simulation.preload_strain.max(), simulation.preload_strain.min()
    extra = section["preload_dependent_relaxation"]
    expected = extra["delay_s_per_strain"] * (extra["reference_strain"] - low) / (high - low)
    (parameter,) = a.extension_parameters()
    assert abs(parameter["value"] - expected) < 3 * parameter["standard_error"] + 0.01 * expected, (
        parameter,
        expected,
    )
    assert a.gain_percent > 50 and a.gain_ci95[0] > 0
    assert (
        result.by_family["preload"]["gain_percent"] > 50
        and result.by_family["preload"]["gain_ci95"][0] > 0
    )
    assert (
        "at the 3 mN preload the model relaxes" in result.sentence()
        and "earlier than the muscle" in result.sentence()
    )
    assert a.diagnostics_after.reduced_chi2 < 1.2 < a.diagnostics_before.reduced_chi2
    shift = {row["name"]: row for row in a.base_parameter_shift()}
    # once the cause is modelled the relaxation time constant returns to the truth (0.12 s)
    assert (
        abs(shift["relaxation.alpha_r_s"]["extended"] - 0.12)
        < 0.1 * 0.12
        < abs(shift["relaxation.alpha_r_s"]["baseline"] - 0.12)
    )


@pytest.mark.slow
def test_shipped_data_verdict_is_named(shipped):
    """The extension holds the shipped truth (its fit's residuals are white), so the right verdict
    is ``named``: after it the held-out misfit is within what a right model gives with its fitted
    parameters' prediction error, which the preload folds carry (an extrapolation to the other
    preload; a test without that error called the shipped data ``partial``)."""
    assert shipped.analysis.verdict == "named", shipped.analysis.remaining_misfit.as_dict()
