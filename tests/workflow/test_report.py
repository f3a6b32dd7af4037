"""The report's front page (cardiocal.findings) and the sweep's summary figure
(cardiocal.plots.sweep_phantom)."""

from __future__ import annotations

import numpy as np
from docutils.core import publish_parts

from cardiocal.findings import discrepancy_section, findings_rst, rst_text
from cardiocal.plots.sweep_phantom import fitted_values, peak_extension_mm


def analysis(verdict: str, sentence: str) -> dict:
    """A discrepancy JSON of each verdict: the partial one with base compliance, the unexplained one
    without."""
    extended = verdict in ("named", "partial")
    ranking = [
        {
            "name": "base_compliance",
            "fitted": True,
            "lrt_p_value": 0.0,
            "heldout_gain_percent": 30.48,
            "score_p_value": 0.0,
            "explained_fraction": 0.7166,
            "parameters": [
                {"name": "compliance_mm", "value": 2.07, "standard_error": 0.04, "units": "mm"}
            ],
        },
        {"name": "marker_time_offset", "fitted": False, "score_p_value": 0.0118},
        {"name": "baseline", "fitted": True},
    ]
    discovery = {
        "label": "hypothesis",
        "heldout_gain_percent": 41.2,
        "terms": [
            {
                "description": (
                    "marker 4 v: a correction times the model track of the other in-plane component"
                ),
                "coefficient": 0.0321,
                "units": "1",
                "ci95": [0.028, 0.036],
                "selection_frequency": 0.97,
            }
        ],
    }
    return {
        "verdict": verdict,
        "cause": "base_compliance" if extended else verdict,
        "sentence": sentence,
        "baseline_heldout_rmse": 1.9367,
        "extended_heldout_rmse": 1.3464 if extended else None,
        "ranking": ranking,
        "remaining_misfit": {"p_value": 3e-4 if verdict != "none" else 0.6, "tolerance": 0.1},
        "diagnostics_before": {"reduced_chi2": 3.7707},
        "diagnostics_after": {"reduced_chi2": 1.8222} if extended else None,
        "discovery": discovery if verdict in ("partial", "unexplained") else None,
    }


MARKERS = {
    "A": {
        "rmse_mm": {"marker1": {"w": 0.30, "v": 0.1}, "marker2": {"w": 0.31, "v": 0.09}},
        "volume_change_percent": {"lv": {"min": 0.0, "max": 3.92}, "rv": {"min": 0.0, "max": 1.79}},
    }
}


def html(rst: str) -> str:
    return publish_parts(rst, writer="html", settings_overrides={"halt_level": 2})["html_body"]


def test_front_page_states_the_findings_with_their_numbers():
    page = html(
        findings_rst(
            {  # the phantom's, fitted on the markers alone (no strain witness)
                **analysis(
                    "partial",
                    "the model under-estimates |w| by 0.54 mm; base compliance explains 72 % "
                    "of it.",
                ),
                "strain_witness": None,
            },
            analysis("unexplained", "at the 3 mN preload the model relaxes 21 ms early."),
            MARKERS,
            analysis(
                "partial",
                (
                    "the baseline misfit is 90.1 times the noise variance; pericardial restraint "
                    "explains 53 %."
                ),
            ),
        )
    )
    # the phantom's section says the strains were left out and how to fit them; the others say
    # nothing of strains
    assert page.count("The tagged-MRI strains are not in this fit") == 1
    assert "config/presets/strain_witness.yaml does)." in page
    fitted = {**analysis("partial", "the strains were fitted."), "strain_witness": {"series": []}}
    assert "tagged-MRI strains are not" not in html(discrepancy_section("Phantom", fitted))
    # the sentence verbatim (|w| literal, not an RST substitution), capitalised
    assert "The model under-estimates |w| by 0.54 mm; base compliance explains 72 % of it." in page
    assert (
        "Verdict: partial: a candidate explains most of the misfit, but structured misfit remains."
        in page
    )
    assert (
        "1.94 noise SDs before and 1.35 after modelling base compliance (test against the noise: p "
        "= 0.0003)"
    ) in page
    assert "reduced chi-square of the fit drops from 3.77 to 1.82" in page
    assert (
        "base compliance: likelihood-ratio test p &lt; 1e-15, held-out gain 30.5 %, explains 72 % "
        "of the excess misfit"
    ) in page
    assert "marker time offset: not fitted (score test p = 0.012)" in page
    assert (
        "other in-plane component: coefficient 0.0321 (95 % CI 0.028 to 0.036), selected in 97 % "
        "of resamples"
    ) in page
    # the second analysis named no cause: it says so, never "no discrepancy"
    assert (
        "Verdict: unexplained: the misfit is beyond the noise and no candidate explains it." in page
    )
    assert "At the 3 mN preload the model relaxes 21 ms early." in page
    assert (
        "Held out, the baseline misses the data by 1.94 noise SDs (test against 1.1 noise SDs: p = "
        "0.0003"
    ) in page
    assert "no discrepancy" not in page.split("Papillary")[1].split("Ventricle")[0]
    # the third family, after the other two
    ventricle = page.split("Ventricle: calibrated 0D model against the pressure-volume recording")[
        1
    ]
    assert (
        "The baseline misfit is 90.1 times the noise variance; pericardial restraint explains 53 %."
        in ventricle
    )
    assert "Case A: largest RMSE of w 0.31 mm (marker 2); LV volume change 0.00 to 3.92 %" in page


def test_rst_markup_in_result_text_is_literal():
    text = "*bold* `code` name_ |sub| back\\slash"
    assert text in html(rst_text(text)).replace("&quot;", '"')


def test_peak_extension_is_the_largest_negative_w():
    time = np.linspace(0.0, 1.0, 11)
    displacement = np.zeros((2, 11, 3, 3))  # two swept values, 11 steps, 3 markers
    for k, amplitude in enumerate((1.0, 2.5, 4.0)):
        displacement[0, :, k, 2] = -amplitude * np.sin(np.pi * time)
        displacement[1, :, k, 2] = -2 * amplitude * np.sin(np.pi * time) + 0.5
        displacement[:, :, k, 0] = -10.0  # u and v are not w
    np.testing.assert_allclose(
        peak_extension_mm(displacement), [[1.0, 2.5, 4.0], [1.5, 4.5, 7.5]], atol=1e-12
    )


def test_fitted_values_are_those_of_fitted_fe_candidates():
    result = analysis("named", "")
    result["ranking"].append(
        {"name": "camera_scale", "fitted": True, "parameters": [{"value": 0.01}]}
    )  # not an FE candidate
    assert fitted_values(result) == {"base_compliance": 2.07}


def test_caption_numbers_convert_units_and_name_every_value():
    from cardiocal.findings import cavity_numbers, markers_numbers

    text = cavity_numbers(
        {
            "edv_m3": 1.414e-4,
            "esv_m3": 9.75e-5,
            "ejection_fraction": 0.3103,
            "peak_pressure_pa": 9342.0,
            "end_diastolic_pressure_pa": 410.0,
            "stroke_work_j": 0.3547,
            "cycles_to_steady_state": 13,
        }
    )
    assert text == (
        "EDV 141.4 mL, ESV 97.5 mL, ejection fraction 31.0 %, peak ventricular pressure 9.34 kPa, "
        "end-diastolic pressure 0.41 kPa, stroke work 0.355 J, periodic after 13 beats.\n"
    )
    markers = markers_numbers(
        {
            "rmse_mm": {"marker1": {"w": 0.3017, "v": 0.1002}},
            "w_peak_underestimate_mm": {"marker1": 0.456},
        }
    )
    assert "marker 1 0.30 / 0.10" in markers and "marker 1 +0.46" in markers
    assert "|w|" in html(markers)


def test_caption_snippets_must_match_the_rules_outputs(tmp_path, repo_root):
    import pytest

    from cardiocal.findings import write_caption_numbers

    results = repo_root / "results"
    needed = [
        results / "compare/markers_case_A.json",
        results / "fiber/calibration.json",
        results / "mesh/quality.csv",
        results / "fe/case_A.h5",
        results / "discrepancy/phantom.json",
        results / "discrepancy/fiber.json",
        results / "cavity0d/pv_calibration.json",
    ]
    if not all(path.exists() for path in needed):
        pytest.skip("needs a workflow run's results/")
    inputs = {
        "markers": {"A": needed[0]},
        "motion": {},
        "fe": {"A": needed[3]},
        "strain": {},
        "cavity": {},
        "calibration": needed[1],
        "quality": needed[2],
        "segmentation": None,
        "discrepancy": {"phantom": needed[4], "fiber": needed[5]},
        "pv_calibration": needed[6],
    }
    with pytest.raises(ValueError, match="do not match the rule's outputs"):
        write_caption_numbers(inputs, {"volumes": tmp_path / "volumes.rst"})
    assert not (tmp_path / "volumes.rst").exists()
