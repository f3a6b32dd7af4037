"""The four verdicts and the discovery on the toy family (tests/discrepancy/toy.py).

- none: clean data; named: a candidate effect; unexplained: an effect that is not a candidate (a
  baseline drift y + slope t); partial: a candidate effect plus the drift. The drift's slope is
  0.02 /s (6 noise SDs at the end of the record), the candidates' magnitudes as in the toy's
  naming test. The discovery, on the unexplained case, must select the time term with a
  coefficient whose interval holds the hidden slope. Each verdict's JSON renders on the front page
  (:func:`cardiocal.findings.discrepancy_section`) with the verdict in words.
"""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

from cardiocal.discrepancy import Settings, analyse
from cardiocal.discrepancy.report_store import read_discrepancy, write_discrepancy
from cardiocal.discrepancy.verdict import explained_fraction, misfit_test
from cardiocal.errors import InputError
from cardiocal.findings import VERDICT_WORDS, discrepancy_section
from cardiocal.io import Meta, write_json

spec = importlib.util.spec_from_file_location("toy", Path(__file__).with_name("toy.py"))
toy = importlib.util.module_from_spec(spec)
spec.loader.exec_module(toy)

SLOPE_PER_S = 0.02


def run(data):
    problem = toy.ToyProblem(data)
    return analyse(
        problem,
        Settings(bootstrap_samples=400, seed=3),
        library=lambda series: toy.library(series, data),
    )


@pytest.mark.parametrize(
    ("hidden", "value", "slope", "verdict", "cause"),
    [
        (None, 0.0, 0.0, "none", "none"),
        ("time_offset", 0.08, 0.0, "named", "time_offset"),
        (None, 0.0, SLOPE_PER_S, "unexplained", "unexplained"),
        ("time_offset", 0.08, 0.5 * SLOPE_PER_S, "partial", "time_offset"),
    ],
)
def test_each_verdict(hidden, value, slope, verdict, cause, tmp_path):
    result = run(toy.synthesize_with_drift(11, hidden, value, slope))
    assert (result.verdict, result.cause) == (verdict, cause), result.as_dict()["ranking"]
    payload = result.as_dict()
    assert payload["remaining_misfit"]["within_noise"] == (verdict in ("none", "named"))
    assert all(
        "uncertainty_method" in e
        for e in payload["ranking"]
        if e["fitted"] and e["name"] != "baseline"
    )
    if verdict in ("named", "partial"):
        (parameter,) = result.extension_parameters()
        assert abs(parameter["value"] - value) < 3 * parameter["standard_error"] + (
            0.1 * value if verdict == "partial" else 0.0
        )
        low, high = payload["explained_fraction_ci95"]
        assert low <= payload["explained_fraction"] <= high and payload["explained_fraction"] > 0.5
    if verdict in ("unexplained", "partial"):
        assert result.discovery is not None
        assert result.discovery.terms and result.discovery.heldout_gain_percent > 0
    else:
        assert result.discovery is None
    # the store takes every verdict's result and gives it back; the front page states the verdict
    # in words, with the discovery (a hypothesis) where there is one
    write_discrepancy(tmp_path / "toy.json", {**payload, "sentence": "the toy's sentence"}, Meta())
    page = discrepancy_section("Toy", read_discrepancy(tmp_path / "toy.json"))
    assert f"**Verdict: {VERDICT_WORDS[verdict]}.**" in page
    assert ("Discovery (hypothesis" in page) == (verdict in ("unexplained", "partial"))


def test_discovery_finds_the_drift_term():
    """Out-of-list drift y + 0.02 t: the discovery's strongest term is the time term, its
    coefficient's interval holds 0.02 /s, it is selected in most resamples and it gains held out."""
    result = run(toy.synthesize_with_drift(5, None, 0.0, SLOPE_PER_S))
    assert result.verdict == "unexplained"
    top = result.discovery.terms[0]
    assert top["name"] == "time", result.discovery.terms
    assert top["ci95"][0] < SLOPE_PER_S < top["ci95"][1]
    assert top["selection_frequency"] > 0.8
    assert result.discovery.heldout_gain_percent > 30
    assert result.discovery.heldout_rms_with < 1.1


def test_misfit_test_respects_the_series_as_unit():
    """White noise of unit SD: within the noise (RMS 1). A structured error of 0.3 noise SDs in
    every one of 400-sample series is within the tolerance 0.1 (RMS 1.044 < 1.1) although a
    white-noise chi-square over all 4,000 samples rejects it (p = 2e-5); one of 0.8 SDs is not."""
    from scipy import stats

    rng = np.random.default_rng(0)
    t = np.linspace(0, 1, 400)
    noise = [rng.normal(0, 1, t.size) for _ in range(10)]
    assert misfit_test(noise, 0.1, 0.01, 2000, 0).within_noise
    small = [n + 0.3 * np.sqrt(2) * np.sin(2 * np.pi * t + k) for k, n in enumerate(noise)]
    chi2 = sum(float(np.sum(s**2)) for s in small)
    assert stats.chi2.sf(chi2, 4000) < 1e-4
    assert misfit_test(small, 0.1, 0.01, 2000, 0).within_noise
    large = [n + 0.8 * np.sqrt(2) * np.sin(2 * np.pi * t + k) for k, n in enumerate(noise)]
    test = misfit_test(large, 0.1, 0.01, 2000, 0)
    assert not test.within_noise and test.rms_ci95[0] > 1.1


def test_explained_fraction_of_an_exact_half():
    """Baseline held-out mean square 3 (excess 2), after 2 (excess 1): half the excess explained."""
    before = [np.full(100, np.sqrt(3.0)) for _ in range(5)]
    after = [np.full(100, np.sqrt(2.0)) for _ in range(5)]
    share, (low, high) = explained_fraction(before, after, 500, 0)
    assert share == pytest.approx(0.5) and low == pytest.approx(0.5) and high == pytest.approx(0.5)


def test_without_a_discovered_term_the_words_follow_the_fit_residuals():
    """No library term: white fit residuals mean the misfit shows only in prediction; autocorrelated
    ones are called structured (never both words for one set of residuals)."""
    from types import SimpleNamespace

    from cardiocal.discrepancy.selection import Analysis

    white = SimpleNamespace(
        diagnostics_after=SimpleNamespace(lag1_autocorrelation=0.001, ljung_box_p_value=0.94),
        diagnostics_before=None,
    )
    coloured = SimpleNamespace(
        diagnostics_after=None,
        diagnostics_before=SimpleNamespace(lag1_autocorrelation=0.62, ljung_box_p_value=1e-30),
    )
    assert "only in predicting held-out conditions" in Analysis._fit_residuals_in_words(white)
    assert "structured" not in Analysis._fit_residuals_in_words(white)
    assert "structured in time (lag-1 autocorrelation 0.62" in Analysis._fit_residuals_in_words(
        coloured
    )


def test_an_unnamed_best_candidate_states_its_parameter_and_interval():
    """Unexplained with a best candidate: the words give what that candidate would say (its fitted
    parameter and 95 % interval), so a reader sees what the data cannot pin; a candidate fitted
    without an interval adds nothing."""
    from types import SimpleNamespace

    from cardiocal.discrepancy.selection import Analysis

    ranking = [
        {
            "name": "base_compliance",
            "parameters": [
                {"name": "compliance_mm", "value": 1.398, "units": "mm", "ci95": [0.0, 4.551]}
            ],
        },
        {
            "name": "camera_scale",
            "parameters": [
                {"name": "scale_error", "value": 0.05, "units": "1", "ci95": [-0.02, 0.12]}
            ],
        },
        {
            "name": "marker_time_offset",
            "parameters": [{"name": "delay_s", "value": 0.001, "units": "s", "ci95": None}],
        },
    ]
    analysis = SimpleNamespace(ranking=ranking)
    assert (
        Analysis._unnamed_parameters_in_words(analysis, "base_compliance")
        == ", with compliance_mm = 1.4 mm, 95 % interval 0 to 4.55 mm, too little to name it"
    )
    # a dimensionless parameter (units "1") has no unit in the words
    assert (
        Analysis._unnamed_parameters_in_words(analysis, "camera_scale")
        == ", with scale_error = 0.05, 95 % interval -0.02 to 0.12, too little to name it"
    )
    assert Analysis._unnamed_parameters_in_words(analysis, "marker_time_offset") == ""


def test_the_stated_method_is_that_of_the_fit_whose_interval_is_stated():
    """An unexplained verdict quotes its best candidate's interval, so the JSON's
    ``uncertainty_method`` is that fit's (witnesses), not the baseline's (noise only, as it has no
    free parameter); a named verdict states its extension's."""
    from types import SimpleNamespace

    from cardiocal.discrepancy.selection import Analysis

    ranking = [
        {"name": "base_compliance", "uncertainty_method": "cluster-robust over 4 markers"},
        {"name": "camera_scale", "uncertainty_method": "noise only"},
        {"name": "baseline"},
    ]
    unexplained = SimpleNamespace(
        ranking=ranking, extended=None, baseline=SimpleNamespace(uncertainty_method="noise only")
    )
    assert (
        Analysis.stated_uncertainty_method(unexplained, "base_compliance")
        == "cluster-robust over 4 markers"
    )
    assert Analysis.stated_uncertainty_method(unexplained, None) == "noise only"
    named = SimpleNamespace(
        ranking=ranking, extended=SimpleNamespace(uncertainty_method="extension's"), baseline=None
    )
    assert Analysis.stated_uncertainty_method(named, "camera_scale") == "extension's"


def test_a_rival_whose_explained_share_overlaps_is_named_beside_the_cause():
    """A fitted candidate whose explained fraction's interval reaches the named one's lower bound is
    reported beside it (the data do not single out the cause by that share); one whose interval
    stays below is not, nor is the baseline."""
    from types import SimpleNamespace

    from cardiocal.discrepancy.selection import Analysis

    ranking = [
        {
            "name": "a",
            "explained_fraction": 0.8,
            "explained_fraction_ci95": [0.6, 0.9],
            "eligible": True,
        },
        {
            "name": "b",
            "explained_fraction": 0.5,
            "explained_fraction_ci95": [0.3, 0.65],
            "eligible": False,
            "extension_on_bound": ["scale"],
        },
        {
            "name": "c",
            "explained_fraction": 0.2,
            "explained_fraction_ci95": [0.1, 0.55],
            "eligible": True,
        },
        {"name": "baseline", "fitted": True},
    ]
    named = SimpleNamespace(
        extended=object(), explained_fraction_ci95=(0.6, 0.9), ranking=ranking, cause="a"
    )
    assert [(r["name"], r["extension_on_bound"]) for r in Analysis.rivals(named)] == [
        ("b", ["scale"])
    ]  # a rival held on its bound says so
    assert (
        Analysis.rivals(
            SimpleNamespace(
                extended=None, explained_fraction_ci95=None, ranking=ranking, cause="unexplained"
            )
        )
        == []
    )


def test_a_candidate_held_on_its_bound_is_not_named():
    """A clock late by 0.08 s is named time_offset while the candidate's bound allows it; with the
    bound at 0.04 s its fit sits there (``extension_on_bound``), it is not eligible, and it is not
    the cause: the data ask for more than the candidate's plausible range."""
    import dataclasses

    from cardiocal.discrepancy import Candidate, registry

    data = toy.synthesize(5, "time_offset", 0.08)
    assert run(data).cause == "time_offset"
    narrow = registry(
        *(
            c
            if c.name != "time_offset"
            else Candidate(
                c.name, c.meaning, (dataclasses.replace(c.parameters[0], lower=-0.04, upper=0.04),)
            )
            for c in toy.CANDIDATES.values()
        )
    )
    problem = toy.ToyProblem(data)
    problem.candidates = narrow
    analysis = analyse(problem, Settings(bootstrap_samples=400, seed=3))
    (entry,) = [e for e in analysis.ranking if e["name"] == "time_offset"]
    assert entry["extension_on_bound"] == ["delta_s"] and not entry["eligible"]
    assert (
        entry["heldout_gain_percent"] > 1.0
    )  # it gains, and would have been eligible without the rule
    assert analysis.cause != "time_offset"


@pytest.mark.parametrize(
    ("damage", "field"),
    [
        (lambda d: d.update(verdict="maybe"), "verdict"),
        (lambda d: d["ranking"][0].pop("fitted"), "ranking.0"),
        (lambda d: d["remaining_misfit"].update(p_value=1.5), "remaining_misfit.p_value"),
        (lambda d: d.update(diagnostics_after=None), "diagnostics_after"),
        (lambda d: d["meta"].update(layout="cardiocal.discrepancy/1"), "meta.layout"),
    ],
)
def test_the_store_refuses_a_result_that_breaks_its_schema(tmp_path, damage, field):
    """A damaged or foreign result file is one line naming the key (a named verdict without the
    extension's diagnostics too); the writer refuses the same payload, and writes nothing."""
    result = run(toy.synthesize_with_drift(11, "time_offset", 0.08, 0.0))
    assert result.verdict == "named"
    document = {**result.as_dict(), "sentence": "the toy's sentence"}
    write_discrepancy(tmp_path / "good.json", document, Meta())
    stored = json.loads((tmp_path / "good.json").read_text())
    damage(stored)
    write_json(tmp_path / "bad.json", stored)
    with pytest.raises(InputError) as error:
        read_discrepancy(tmp_path / "bad.json")
    assert error.value.field == field and "\n" not in str(error.value), str(error.value)
    if field != "meta.layout":
        stored.pop("meta")
        with pytest.raises(ValueError, match=field.split(".")[0]):
            write_discrepancy(tmp_path / "refused.json", stored, Meta())
        assert not (tmp_path / "refused.json").exists()
