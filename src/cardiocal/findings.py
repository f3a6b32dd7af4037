"""The report's front page: the workflow's findings in plain sentences (reStructuredText).

Rule ``summarize_findings`` writes ``results/report/findings.rst`` from the discrepancy stage's
results (``results/discrepancy/phantom.json``, ``fiber.json`` and ``cavity0d.json``) and the
comparison summaries; ``workflow/report/workflow.rst``, the report's global description, includes
it. Every number on the page is read from those files; nothing is recomputed here.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from cardiocal.io.atomic import atomic_path
from cardiocal.io.tables import read_json
from cardiocal.units import unit_suffix

if TYPE_CHECKING:
    from cardiocal.motion.store import ApexMotionFit
    from cardiocal.phantom.fe_store import PhantomCase

_RST_SPECIAL = "\\|*`_"


def rst_text(text: str) -> str:
    """``text`` with reStructuredText's inline markup characters escaped (``|w|`` stays literal)."""
    return "".join("\\" + ch if ch in _RST_SPECIAL else ch for ch in text)


def p_value(p: float) -> str:
    """A p-value as a reader quotes it (those that underflow to 0 in double
    precision as < 1e-15)."""
    return "p < 1e-15" if p < 1e-15 else f"p = {p:.2g}"


def _label(name: str) -> str:
    return name.replace("_", " ")


def candidate_line(entry: Mapping[str, Any]) -> str:
    """One candidate of a discrepancy ranking: its test, held-out gain and the share of the excess
    misfit it explains, or why it was not fitted."""
    name = _label(entry["name"])
    if not entry.get("fitted"):
        return f"{name}: not fitted (score test {p_value(entry['score_p_value'])})"
    share = entry.get("explained_fraction")
    explained = "" if share is None else f", explains {100 * share:.0f} % of the excess misfit"
    return (
        f"{name}: likelihood-ratio test {p_value(entry['lrt_p_value'])}, "
        f"held-out gain {entry['heldout_gain_percent']:.1f} %{explained}"
    )


#: the verdicts in the words of the front page
VERDICT_WORDS = {
    "none": "no discrepancy: the baseline predicts the held-out data within the noise",
    "named": "named: one candidate explains the misfit down to the noise",
    "partial": "partial: a candidate explains most of the misfit, but structured misfit remains",
    "unexplained": "unexplained: the misfit is beyond the noise and no candidate explains it",
}


def discrepancy_section(title: str | None, result: Mapping[str, Any]) -> str:
    """The findings of one discrepancy analysis (the JSON of rule discrepancy_phantom or _fiber),
    under ``title`` (none: for a caption)."""
    sentence = result["sentence"][:1].upper() + result["sentence"][1:]
    before, after = result["diagnostics_before"], result["diagnostics_after"]
    remaining = result["remaining_misfit"]
    lines = ([title, "~" * len(title), ""] if title else []) + [
        f"**Verdict: {rst_text(VERDICT_WORDS[result['verdict']])}.**",
        "",
        rst_text(sentence),
        "",
    ]
    if after is not None:
        lines.append(
            rst_text(
                f"Held out, the model misses the data by {result['baseline_heldout_rmse']:.3g} "
                f"noise SDs before and {result['extended_heldout_rmse']:.3g} after modelling "
                f"{_label(result['cause'])} (test against the noise: "
                f"{p_value(remaining['p_value'])}); the reduced chi-square of the fit drops from "
                f"{before['reduced_chi2']:.3g} to {after['reduced_chi2']:.3g}."
            )
        )
    else:
        lines.append(
            rst_text(
                f"Held out, the baseline misses the data by {result['baseline_heldout_rmse']:.3g} "
                f"noise SDs (test against {1 + remaining['tolerance']:g} noise SDs: "
                f"{p_value(remaining['p_value'])}; reduced chi-square of the fit "
                f"{before['reduced_chi2']:.3g})."
            )
        )
    if result.get("uncertainty_method"):
        lines += ["", rst_text(f"Intervals: {result['uncertainty_method']}.")]
    # the phantom's JSON has key strain_witness, null when no strain series was fitted
    if "strain_witness" in result and result["strain_witness"] is None:
        lines += [
            "",
            rst_text(
                "The tagged-MRI strains are not in this fit, only the markers: it fits them "
                "beside the markers in the cases with a tagged series when "
                "discrepancy_phantom.strain_witness.components names them (as "
                "config/presets/strain_witness.yaml does)."
            ),
        ]
    discovery = result.get("discovery")
    if discovery and discovery["terms"]:
        lines += [
            "",
            rst_text(
                f"Discovery ({discovery['label']}), held-out gain "
                f"{discovery['heldout_gain_percent']:.0f} %:"
            ),
            "",
        ]
        lines += [
            f"- {rst_text(t['description'])}: coefficient {t['coefficient']:.3g}"
            f"{rst_text(unit_suffix(t['units']))} (95 % CI {t['ci95'][0]:.3g} to "
            f"{t['ci95'][1]:.3g}), selected in {100 * t['selection_frequency']:.0f} % of resamples"
            for t in discovery["terms"][:5]
        ]
    lines += ["", "Candidates, in the order of their score test:", ""]
    lines += [
        f"- {rst_text(candidate_line(entry))}"
        for entry in result["ranking"]
        if entry["name"] != "baseline"
    ]
    return "\n".join(lines) + "\n"


#: the front page's title of each discrepancy family, in the page's order
FAMILY_TITLES = {
    "phantom": "Phantom: FE model against the surface markers",
    "fiber": "Papillary muscle: calibrated 1D fibre against the twitches",
    "cavity0d": "Ventricle: calibrated 0D model against the pressure-volume recording",
}


def findings_rst(
    phantom: Mapping[str, Any],
    fiber: Mapping[str, Any],
    markers: Mapping[str, Mapping[str, Any]],
    cavity0d: Mapping[str, Any] | None = None,
) -> str:
    """The front page: the discrepancy findings of every family, then the marker
    comparison of every case.

    ``markers`` maps each case to its ``results/compare/markers_case_<case>.json``.
    """
    families = {"phantom": phantom, "fiber": fiber, "cavity0d": cavity0d}
    parts = [
        "Findings",
        "--------",
        "",
        "What each model gets wrong, the cause among the candidate "
        "extensions, and the gain of modelling it on data held out of the fit "
        "(errors in units of the measurement-noise SD estimated from the data).",
        "",
        *(
            discrepancy_section(title, family)
            for name, title in FAMILY_TITLES.items()
            if (family := families[name]) is not None
        ),
        "Marker comparison of the paper's model (base fixed, neo-Hookean)",
        "~" * 64,
        "",
    ]
    for case, summary in sorted(markers.items()):
        worst = max(summary["rmse_mm"].items(), key=lambda item: item[1]["w"])
        lv, rv = summary["volume_change_percent"]["lv"], summary["volume_change_percent"]["rv"]
        parts.append(
            rst_text(
                f"- Case {case}: largest RMSE of w {worst[1]['w']:.2f} mm "
                f"({worst[0].replace('marker', 'marker ')}); LV volume change "
                f"{lv['min']:.2f} to {lv['max']:.2f} %, RV {rv['min']:.2f} to {rv['max']:.2f} %."
            )
        )
    return "\n".join(parts) + "\n"


def write_findings(
    phantom_json: str | Path,
    fiber_json: str | Path,
    markers_json: Mapping[str, str | Path],
    output_rst: str | Path,
    cavity0d_json: str | Path | None = None,
) -> str:
    """Rule ``summarize_findings``: read the result files, write the front page
    atomically, return it."""

    from cardiocal.discrepancy.report_store import read_discrepancy
    from cardiocal.phantom.compare_store import read_marker_comparison

    cavity0d = read_discrepancy(cavity0d_json) if cavity0d_json is not None else None
    text = findings_rst(
        read_discrepancy(phantom_json),
        read_discrepancy(fiber_json),
        {case: read_marker_comparison(path) for case, path in markers_json.items()},
        cavity0d,
    )
    with atomic_path(output_rst) as tmp:
        tmp.write_text(text)
    return text


# -- the numbers behind each figure, included by the figures' captions (workflow/report/*.rst) --


def _marker(name: str) -> str:
    return name.replace("marker", "marker ")


def markers_numbers(summary: Mapping[str, Any]) -> str:
    """Caption numbers of one case's marker figure
    (``results/compare/markers_case_<case>.json``)."""
    rmse = "; ".join(
        f"{_marker(m)} {c['w']:.2f} / {c['v']:.2f}" for m, c in sorted(summary["rmse_mm"].items())
    )
    peak = "; ".join(
        f"{_marker(m)} {v:+.2f}" for m, v in sorted(summary["w_peak_underestimate_mm"].items())
    )
    return (
        rst_text(
            f"RMSE of w / v (mm): {rmse}. Measured minus model |w| at its "
            f"extreme (mm; > 0: the model under-estimates): {peak}."
        )
        + "\n"
    )


def volumes_numbers(markers: Mapping[str, Mapping[str, Any]]) -> str:
    """Caption numbers of the cavity-volume figure: the range of (V - V0) / V0 of every case."""
    parts = []
    for case, summary in sorted(markers.items()):
        lv, rv = summary["volume_change_percent"]["lv"], summary["volume_change_percent"]["rv"]
        parts.append(
            f"case {case}: LV {lv['min']:.2f} to {lv['max']:.2f} "
            f"%, RV {rv['min']:.2f} to {rv['max']:.2f} %"
        )
    return rst_text("This run: " + "; ".join(parts) + ".") + "\n"


def strain_numbers(summary: Mapping[str, Any]) -> str:
    """Caption numbers of one case's BSDIR figure (``results/compare/strain_case_<case>.json``):
    the RMSE and the peak strains of every sector."""
    parts = []
    for sector in sorted(summary["rmse"]):
        rmse = ", ".join(f"{k} {v:.3f}" for k, v in summary["rmse"][sector].items())
        peaks = ", ".join(
            f"{k} {v['bsdir']:.3f} / {v['fe']:.3f}"
            for k, v in summary["peak_strain"][sector].items()
        )
        parts.append(f"sector {sector}: RMSE BSDIR - FE {rmse}; peak strain BSDIR / FE {peaks}")
    return rst_text(". ".join(parts) + ".") + "\n"


def cavity_numbers(summary: Mapping[str, Any]) -> str:
    """Caption numbers of one 0D beat (``results/cavity0d/<set>.json``)."""
    return (
        rst_text(
            f"EDV {summary['edv_m3'] * 1e6:.1f} mL, ESV {summary['esv_m3'] * 1e6:.1f} "
            f"mL, ejection fraction {100 * summary['ejection_fraction']:.1f} %, peak "
            f"ventricular pressure {summary['peak_pressure_pa'] / 1e3:.2f} kPa, "
            f"end-diastolic pressure {summary['end_diastolic_pressure_pa'] / 1e3:.2f} "
            f"kPa, stroke work {summary['stroke_work_j']:.3f} J, periodic after "
            f"{summary['cycles_to_steady_state']} beats."
        )
        + "\n"
    )


def pv_calibration_numbers(summary: Mapping[str, Any]) -> str:
    """Caption numbers of the 0D model's PV-loop calibration
    (``results/cavity0d/pv_calibration.json``)."""
    fitted = ", ".join(
        f"{name} = {p['value']:.4g} +- {p['standard_error']:.2g}"
        for name, p in summary["parameters"].items()
    )
    beat, measured = summary["beat"], summary["measured"]
    return (
        rst_text(
            f"{summary['sentence']} Fitted: {fitted}. Model / measured: EDV "
            f"{beat['edv_m3'] * 1e6:.1f} / {measured['edv_m3'] * 1e6:.1f} mL, ESV "
            f"{beat['esv_m3'] * 1e6:.1f} / {measured['esv_m3'] * 1e6:.1f} mL, "
            f"peak pressure {beat['peak_pressure_pa'] / 1e3:.2f} / "
            f"{measured['peak_pressure_pa'] / 1e3:.2f} kPa (measured: noisy extremes)."
        )
        + "\n"
    )


def fiber_numbers(calibration: Mapping[str, Any]) -> str:
    """Caption numbers of the fibre calibration (``results/fiber/calibration.json``)."""
    fitted = ", ".join(
        f"{k} = {p['value']:.4g} +- {p['standard_error']:.2g}{unit_suffix(p['units'])}"
        for k, p in calibration["parameters"].items()
    )
    twitches = calibration["twitches"]
    worst_force = max(t["force_rmse_mn"] for t in twitches)
    worst_length = max(t["length_rmse_mm"] for t in twitches)
    return (
        rst_text(
            f"Calibrated: {fitted}. Over the {len(twitches)} twitches the largest "
            f"RMSE is {worst_length * 1e3:.1f} um in length and {worst_force:.2f} mN in "
            f"force (noise SD {calibration['noise_sd']['length_mm'] * 1e3:.1f} um, "
            f"{calibration['noise_sd']['force_mn']:.2f} mN); "
            f"residual SD {calibration['residual_sd_in_noise_units']:.3g} noise SDs."
        )
        + "\n"
    )


def mesh_numbers(quality: Mapping[str, float], segmentation: Mapping[str, Any] | None) -> str:
    """Caption numbers of the mesh figures (``results/mesh/quality.csv``, ``segmentation.json``)."""
    text = (
        f"{int(quality['elements'])} ten-node tetrahedra, {int(quality['nodes'])} nodes, "
        f"wall {quality['solid_volume_ml']:.1f} mL, LV cavity {quality['lv_cavity_volume_ml']:.1f} "
        f"mL, RV cavity {quality['rv_cavity_volume_ml']:.1f} mL; smallest dihedral angle "
        f"{quality['min_dihedral_deg']:.1f} deg, 5th percentile radius ratio "
        f"{quality['radius_ratio_p5']:.2f}."
    )
    if segmentation is not None:
        text += (
            f" Segmentation: threshold {segmentation['threshold']:.4g} (image "
            f"units), body {segmentation['body_volume_ml']:.1f} mL, "
            f"{segmentation['cavity_openings']} cavity openings, "
            f"isolated objects removed {sum(segmentation['removed_objects_ml']):.2f} mL."
        )
    return rst_text(text) + "\n"


def motion_numbers(motion: ApexMotionFit) -> str:
    """Caption numbers of one case's apex-motion figure: the range of w and theta and the
    inliers among the camera points."""
    import numpy as np

    w, theta = motion.table.w_mm, motion.table.theta_rad
    inliers = {
        k: (int(np.sum(points.inlier)), points.inlier.size) for k, points in motion.points.items()
    }
    return (
        rst_text(
            f"w from {w.min():.2f} to {w.max():.2f} mm, theta from {theta.min():.4f} to "
            f"{theta.max():.4f} rad; inliers {inliers['w'][0]} of {inliers['w'][1]} (w) and "
            f"{inliers['theta'][0]} of {inliers['theta'][1]} (theta) camera points."
        )
        + "\n"
    )


def fe_numbers(cases: Mapping[str, PhantomCase]) -> str:
    """Caption numbers of the FE field figures (shape, stress, transmural strains) of every case:
    the largest displacement, the range of the Cauchy stress components and of the transmural
    Green strains Err and Ezz, at the largest extension; and whether an element folds
    (:func:`cardiocal.phantom.stage.folds_in_words`)."""
    import numpy as np

    from cardiocal.phantom.stage import folds_in_words

    parts = []
    for name, case in sorted(cases.items()):
        extension, compression = case.fields["extension"], case.fields["compression"]
        u = np.linalg.norm(extension.displacement_mm, axis=1).max()
        u_c = np.linalg.norm(compression.displacement_mm, axis=1).max()
        stress = extension.cauchy_kpa
        strains = {
            k: np.concatenate([case.paths[p].strain["extension"][k] for p in sorted(case.paths)])
            for k in ("rr", "zz")
        }
        folds = folds_in_words(
            case.min_node_jacobian[1:], case.min_node_jacobian_centroid_mm[1:], case.time_s[1:]
        )
        parts.append(
            f"case {name}: largest displacement {u:.1f} mm at extension, "
            f"{u_c:.1f} mm at compression; Cauchy stress components {stress.min():.1f} to "
            f"{stress.max():.1f} kPa at extension; along the paths Err "
            f"{strains['rr'].min():.3f} to {strains['rr'].max():.3f}, Ezz "
            f"{strains['zz'].min():.3f} to {strains['zz'].max():.3f}; " + folds
        )
    return rst_text("This run: " + "; ".join(parts) + ".") + "\n"


def write_caption_numbers(inputs: Mapping[str, Any], outputs: Mapping[str, str | Path]) -> None:
    """Rule ``caption_numbers``: one reStructuredText snippet a figure family, written atomically.

    ``inputs`` holds the result files by kind (``markers``, ``motion``, ``fe``: {case: path},
    ``strain``: {case: path}, ``cavity``: {set: path}, ``discrepancy``: {"phantom", "fiber",
    "cavity0d": path}, ``calibration``, ``pv_calibration``, ``quality``, ``segmentation`` (or
    None)); ``outputs`` maps each snippet's name (``markers_case_A``, ``volumes``, ...) to its path.
    """
    import csv

    from cardiocal.calibrate.fiber_store import read_calibration_summary
    from cardiocal.calibrate.pv_store import PVCalibrationRecord
    from cardiocal.discrepancy.report_store import read_discrepancy
    from cardiocal.imaging.strain_store import read_strain_comparison
    from cardiocal.motion.store import read_apex_motion_fit
    from cardiocal.phantom.compare_store import read_marker_comparison
    from cardiocal.phantom.fe_store import PhantomCase
    from cardiocal.reduced.cavity_store import CavityRecord

    markers = {case: read_marker_comparison(path) for case, path in inputs["markers"].items()}
    with open(inputs["quality"], newline="") as handle:
        quality = {row["metric"]: float(row["value"]) for row in csv.DictReader(handle)}
    texts = {
        "volumes": volumes_numbers(markers),
        "fe_fields": fe_numbers({case: PhantomCase.read(p) for case, p in inputs["fe"].items()}),
        "fiber": fiber_numbers(read_calibration_summary(inputs["calibration"])),
        "mesh": mesh_numbers(
            quality, read_json(inputs["segmentation"]) if inputs.get("segmentation") else None
        ),
    }
    texts |= {
        f"discrepancy_{name}": discrepancy_section(None, read_discrepancy(path))
        for name, path in inputs["discrepancy"].items()
    }
    texts |= {f"markers_case_{case}": markers_numbers(summary) for case, summary in markers.items()}
    texts |= {
        f"motion_case_{case}": motion_numbers(read_apex_motion_fit(path))
        for case, path in inputs["motion"].items()
    }
    texts |= {
        f"strain_case_{case}": strain_numbers(read_strain_comparison(path))
        for case, path in inputs["strain"].items()
    }
    texts |= {
        f"cavity0d_{name}": cavity_numbers(CavityRecord.read_metrics(path))
        for name, path in inputs["cavity"].items()
    }
    texts["pv_calibration"] = pv_calibration_numbers(
        PVCalibrationRecord.read_summary(inputs["pv_calibration"])
    )
    if set(texts) != set(outputs):
        raise ValueError(
            f"caption snippets {sorted(texts)} do not match the rule's outputs {sorted(outputs)}"
        )
    for name, text in texts.items():
        with atomic_path(outputs[name]) as tmp:
            tmp.write_text(text)
