"""The phantom family's stated uncertainty: leave-one-marker-out jackknife against a local model
error.

A synthetic surrogate (no FE): four markers whose w follows the drive, -a_m sin(pi t), plus what an
elastic base adds, -b_m c / (c + 5 mm) sin(pi t), tabulated at the sweep values like the FE runs.
The "measured" tracks are the same model at the true compliance sampled at 200 Hz with 0.1 mm of
noise. With a consistent model the stage's compliance is right to its statistical standard error
and the markers agree. When the model gets one marker wrong (the measured marker 4 feels a third of
the support the model gives it, as the shipped data's marker 4 near the driven apex rim), the fit is
biased by many statistical standard errors; leaving marker 4 out recovers the truth, and the
95 % interval with the markers as witnesses of model error (cluster-robust, Student's t with three
degrees of freedom) covers it.
"""

from __future__ import annotations

import numpy as np
import pytest

from cardiocal.discrepancy import Settings, analyse
from cardiocal.discrepancy.phantom import (
    CaseTrajectories,
    PhantomProblem,
    marker_jackknife,
    sentence,
)
from cardiocal.phantom.markers import MeasuredComponent

TRUE_COMPLIANCE_MM = 3.675
MARKERS = (1, 2, 3, 4)
DRIVE_MM = {1: 3.0, 2: 5.0, 3: 8.0, 4: 11.0}  # a_m: w amplitude of the fixed-base model
SUPPORT_MM = {1: 1.6, 2: 1.4, 3: 1.1, 4: 0.8}  # b_m: what the elastic base adds at c >> 5 mm
NOISE_MM = 0.1
SWEEP = {
    "base_compliance": np.array([0.0, 1.0, 2.0, 3.0, 4.0, 6.0, 10.0]),
    "material_stiffening": np.array([0.0, 1.0]),
}


def w_mm(time_s, marker, compliance_mm, support_factor=1.0):
    shape = np.sin(np.pi * time_s)
    return (
        -(
            DRIVE_MM[marker]
            + support_factor * SUPPORT_MM[marker] * compliance_mm / (compliance_mm + 5.0)
        )
        * shape
    )


def v_mm(time_s, marker):
    return 0.3 * marker * np.sin(np.pi * time_s) ** 2


def trajectories() -> CaseTrajectories:
    time_s = np.linspace(0.0, 1.0, 21)

    def stack(compliance_mm, stiffening):
        out = np.zeros((time_s.size, len(MARKERS), 3))
        for i, marker in enumerate(MARKERS):
            out[:, i, 1] = v_mm(time_s, marker)
            out[:, i, 2] = w_mm(time_s, marker, compliance_mm) * (1.0 + 0.002 * stiffening)
        return out

    displacement = {
        "base_compliance": np.stack([stack(c, 0.0) for c in SWEEP["base_compliance"]]),
        "material_stiffening": np.stack([stack(0.0, s) for s in SWEEP["material_stiffening"]]),
    }
    references = np.array([[0.0, 10.0 * m, 0.0] for m in MARKERS])
    return CaseTrajectories(
        time_s,
        MARKERS,
        SWEEP,
        displacement,
        references,
        np.zeros((time_s.size, len(MARKERS), 3, 3)),
    )


def measured(seed, marker4_support_factor):
    rng = np.random.default_rng(seed)
    frames = np.arange(0.0, 1.0 + 1e-9, 1.0 / 200.0)
    components = []
    for marker in MARKERS:
        factor = marker4_support_factor if marker == 4 else 1.0
        rest = rng.normal(0.0, 20.0, 2)
        components.append(
            MeasuredComponent(
                marker,
                "v",
                frames,
                rest[0] + v_mm(frames, marker) + rng.normal(0.0, NOISE_MM, frames.size),
            )
        )
        components.append(
            MeasuredComponent(
                marker,
                "w",
                frames,
                rest[1]
                + w_mm(frames, marker, TRUE_COMPLIANCE_MM, factor)
                + rng.normal(0.0, NOISE_MM, frames.size),
            )
        )
    return components


def stage(marker4_support_factor):
    problem = PhantomProblem(
        {case: trajectories() for case in "AB"},
        {case: measured(k, marker4_support_factor) for k, case in enumerate("AB")},
    )
    settings = Settings(bootstrap_samples=200, seed=1, min_gain_percent=2.0)
    analysis = analyse(problem, settings)
    assert analysis.cause == "base_compliance", analysis.ranking
    (parameter,) = analysis.extension_parameters()
    return parameter, marker_jackknife(problem, analysis, settings), analysis


def test_consistent_markers_agree_and_the_fit_is_right():
    parameter, jackknife, _ = stage(1.0)
    assert abs(parameter["value"] - TRUE_COMPLIANCE_MM) < 3 * parameter["standard_error"], parameter
    assert set(jackknife["left_out"]) == {f"marker{m}" for m in MARKERS}
    # the markers agree within the noise: the between-marker error is of the statistical one's size
    assert jackknife["jackknife_se"] < 3 * jackknife["statistical_se"], jackknife
    low, high = parameter["ci95"]
    assert low < TRUE_COMPLIANCE_MM < high, parameter
    # consistent markers: the witness error is of the noise-only error's size (no model error)
    assert parameter["model_error_standard_error"] < 3 * parameter["standard_error"], parameter


def test_a_marker_the_model_gets_wrong_stands_apart_and_the_witness_interval_covers_the_truth():
    parameter, jackknife, analysis = stage(1.0 / 3.0)
    error = abs(parameter["value"] - TRUE_COMPLIANCE_MM)
    assert error > 5 * parameter["standard_error"], (
        parameter
    )  # the noise-only error does not cover it
    assert jackknife["most_apart"] == "marker4"
    assert (
        abs(jackknife["left_out"]["marker4"] - TRUE_COMPLIANCE_MM) < 3 * parameter["standard_error"]
    ), jackknife
    low, high = parameter["ci95"]
    assert low < TRUE_COMPLIANCE_MM < high, parameter
    # the markers as four witnesses: t with three degrees of freedom, not the normal's 1.96
    se = parameter["model_error_standard_error"]
    assert se > 5 * parameter["standard_error"], parameter
    assert high - low == pytest.approx(2 * 3.182 * se, rel=1e-3) or low == 0.0
    # the jackknife, its leave-one-out relative, agrees on the size of the between-marker error
    assert 0.5 < jackknife["jackknife_se"] / se < 2.0, (jackknife, parameter)
    text = sentence(analysis, 36.75, {"marker1": 0.5}, jackknife)
    assert (
        f"95 % interval {low:.3g} to {high:.3g} mm (model error from the spread over 4 markers, t "
        "with 3 degrees of freedom"
    ) in text
    assert "without marker 4 it is" in text
    assert f"(95 % CI {analysis.gain_ci95[0]:.0f} to {analysis.gain_ci95[1]:.0f} %)" in text


def test_a_dimensionless_cause_is_stated_without_a_unit():
    """A named dimensionless cause (the camera's scale error, units "1"): its value, interval,
    noise-only error and the jackknife's value stand without a unit in the sentence, where the
    compliance's carry mm (``test_a_marker_the_model_gets_wrong_stands_apart...``)."""
    from types import SimpleNamespace

    parameter = {
        "name": "scale_error",
        "value": 0.0479,
        "units": "1",
        "ci95": [0.031, 0.065],
        "standard_error": 0.004,
    }
    analysis = SimpleNamespace(
        verdict_words=lambda: "camera scale explains it",
        extended=SimpleNamespace(uncertainty_label="witnesses"),
        extension_parameters=lambda: [parameter],
        gain_ci95=(10.0, 30.0),
        gain_percent=20.0,
        cause="camera_scale",
    )
    jackknife = {"most_apart": "marker4", "left_out": {"marker4": 0.052}}
    text = sentence(analysis, 36.75, {"marker1": 0.5}, jackknife)
    assert (
        "scale_error = 0.0479, 95 % interval 0.031 to 0.065 (witnesses; noise only +- 0.004); "
        "the markers disagree: without marker 4 it is 0.052;"
    ) in text
