"""The oracle of the phantom's hidden effects: one seeded case written by
:mod:`cardiocal.synth.phantom_effects`, run through the stage on its files alone, checked against
the right answer of the verdict contract.

The stage, as a user's run does it: the apex motion of every case fitted from the tracks (w from
the side camera), the FE candidates on the FE model of the stage's mesh (the 8 mm tube) with the
tube's stage parameters (tests/phantom/test_stage.py ``STAGE_PARAMS``), Gauss-Newton on its runs
with exact slopes (:func:`cardiocal.discrepancy.phantom_fe.analyse_on_fe`) and
:func:`cardiocal.discrepancy.selection.analyse` with the shipped config's ``discrepancy_phantom``
settings (``fe_runs`` among them: :func:`stage_settings`) and the phantom's discovery library.

Right answer: no effect -> verdict ``none``; a candidate kind -> ``named`` or ``partial`` with that
candidate as the cause; an effect that is no candidate -> ``unexplained`` or ``partial``. An effect
the stage's misfit test cannot be expected to see is answered right by ``none`` too. That power is
computed, not picked (:func:`detection_power`): the case's own noise-free effect series
(:func:`cardiocal.synth.phantom_effects.effect_series_noise_sds`) plus fresh white noise, each
series' mean removed as the stage removes it, through the stage's test
(:func:`cardiocal.discrepancy.verdict.misfit_test` at the config's tolerance and level) with exact
parameters. No fit absorbs any of the effect there, so this is an upper bound on the stage's
power. Below :data:`DETECTION_POWER` the effect lies in the test's indifference zone: between the
tolerance, where a level-alpha test of "within the tolerance" rejects with probability alpha, and
the size it detects four times in five, ``none`` is as right as the effect's own answer. Under the
kinematic drive a stiffening gel moves the markers by 0.1-0.3 noise SDs (the exponential gel with b
from 4 to 20, measured on the tube), never more, so ``none`` is its answer.
A named candidate's parameter is compared with the hidden magnitude in its terms
(:func:`value_check`).

Seeds. :data:`DEVELOPMENT_SEEDS` (seeds 0-6, one of each kind) are the ones the generator and this
oracle were written against; the fast cases of the default suite are development seeds.
:data:`EVALUATION_SEEDS` (8000-8055: 8 of each of the 7 kinds) are for the confusion table only,
run with the method and this oracle frozen (the refit parameter error, the gain beyond it, no
candidate named on its bound, the FE candidates on the FE model, ``none`` right below
:data:`DETECTION_POWER`); a changed method or oracle is evaluated on 9200-9255 (9000-9015 are
this family's coverage study, :data:`COVERAGE_SEEDS`, and 9000-9031 its study on segmented meshes,
:data:`SEGMENTED_COVERAGE_SEEDS`; the fibre's 9100-9299 and 9300-9363 seed
another generator, so sharing numbers with them shares nothing). Seeds 1000-1055, 2000-2055,
3000-3055, 4000-4055, 5000-5055, 6000-6055 and 7000-7055 served in choosing the method (its
held-out misfit test, the parameter error, the FE candidates on the FE model, the rule for
``none``), so they count as development seeds too.
"""

from __future__ import annotations

import copy
import dataclasses
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from cardiocal.discrepancy.phantom import analysis_settings, phantom_candidates
from cardiocal.discrepancy.phantom_fe import (
    RefineSettings,
    analyse_on_fe,
    case_model,
    mesh_error_of,
)
from cardiocal.discrepancy.selection import Analysis, Settings
from cardiocal.discrepancy.verdict import VerdictSettings, misfit_test
from cardiocal.motion import fit_apex_motion, read_cameras, read_marker_tracks
from cardiocal.motion.store import ApexMotionTable
from cardiocal.phantom.markers import MarkerView, screen_markers
from cardiocal.phantom.stage import PhantomSettings
from cardiocal.synth.markers import frame_times
from cardiocal.synth.phantom_effects import (
    CANDIDATE_KINDS,
    KINDS,
    HiddenEffect,
    Tissue,
    TissueMotion,
    TruthMeshes,
    draw_compliance_case,
    draw_effect,
    effect_series_noise_sds,
    effect_size_noise_sds,
    tissue_motion,
    write_case,
)

from .conftest import STUDY_GEOMETRY_RADIAL_SCALE, STUDY_MESH_ERROR
from .segmented_tube import segmented_tube
from .test_stage import STAGE_PARAMS

DEVELOPMENT_SEEDS = range(0, 100)
EVALUATION_SEEDS = range(8000, 8000 + 8 * len(KINDS))
APEX_MARKER = 5
#: an effect the stage's misfit test detects with less power than this may be answered ``none``
#: (module docstring): the usual design power of a test
DETECTION_POWER = 0.8
#: noise draws of :func:`detection_power` (its standard error at 0.8 is 0.02)
POWER_DRAWS = 400


def right_verdicts(kind: str, detectable: bool = True) -> tuple[str, ...]:
    """The verdicts that answer a case of ``kind`` right (module docstring); ``detectable``: the
    stage's misfit test detects the effect with at least :data:`DETECTION_POWER`."""
    if kind == "none":
        return ("none",)
    either = ("named", "partial") if kind in CANDIDATE_KINDS else ("unexplained", "partial")
    return either if detectable else either + ("none",)


def detection_power(
    effect_series: list[np.ndarray],
    verdict: VerdictSettings,
    bootstrap_samples: int,
    seed: int,
    draws: int = POWER_DRAWS,
) -> float:
    """The probability that the stage's misfit test rejects "within the tolerance" for the effect
    ``effect_series`` (noise SDs, mean-free,
    :func:`cardiocal.synth.phantom_effects.effect_series_noise_sds`) under unit white noise with
    each series' mean removed, at exact parameters (module docstring); ``draws`` noise realisations
    seeded by ``seed``."""
    rng = np.random.default_rng([seed, 80])
    rejected = 0
    for draw in range(draws):
        noise = [rng.standard_normal(d.size) for d in effect_series]
        noisy = [d + z - z.mean() for d, z in zip(effect_series, noise, strict=True)]
        rejected += not misfit_test(
            noisy, verdict.noise_tolerance, verdict.alpha, bootstrap_samples, seed + draw
        ).within_noise
    return rejected / draws


def value_check(effect: HiddenEffect, value: float, se: float) -> str | None:
    """A failure line if the named candidate's parameter disagrees with the hidden magnitude in its
    terms, else None.

    Clock: the constant delay cannot follow the drift, so within 3 standard errors plus half the
    drift's spread of the delay over the cycle. Camera scale: within 3 standard errors plus 10 %
    (the candidate follows the material points the scale error moves to first order, but not the
    pinhole's magnification changing with each marker's depth during the cycle: on development
    seeds 4 and 11, 0.0696 +- 0.0015 against 0.0637 and -0.0441 +- 0.0015 against -0.0489; as a
    factor on the displacement alone it fell 13 % and 28 % short).
    Pad and exponential gel: other functional forms than the Winkler spring and Yeoh, so their
    nominal magnitudes fix only the order, within a factor 3 (the pad's normal stiffness exceeds
    its shear stiffness, so the fitted compliance falls below the nominal shear compliance)."""
    truth = effect.truth_value
    if effect.kind == "marker_time_offset":
        allowed = 3 * se + 0.5 * effect.details["delay_spread_s"]
    elif effect.kind == "camera_scale":
        allowed = 3 * se + 0.1 * abs(truth)
    else:
        return (
            None
            if truth / 3 < value < 3 * truth
            else f"{value:.4g} outside a factor 3 of the nominal {truth:.4g}"
        )
    return (
        None
        if abs(value - truth) < allowed
        else f"{value:.4g} +- {se:.2g}, truth {truth:.4g} (allowed {allowed:.2g})"
    )


def discovery_matches(effect: HiddenEffect, terms: list[str]) -> bool | None:
    """Whether the strongest discovered term has the hidden effect's form: for a slipping bead a
    term of its marker, for a rolled camera the other in-plane component's track; None for the
    other kinds (discovery is a hypothesis: recorded, not a failure)."""
    if effect.kind == "marker_slip":
        return bool(terms) and terms[0].startswith(f"marker{effect.slip[0]}_")
    if effect.kind == "camera_roll":
        return bool(terms) and terms[0].endswith("other component")
    return None


@dataclass(frozen=True)
class StageSettings:
    """The stage's method and FE runs, as the shipped config's ``discrepancy_phantom`` sets them."""

    analysis: Settings
    fe_runs: RefineSettings
    #: ``discrepancy_phantom.mesh_error``: refine, refinement, order
    mesh_error: dict[str, Any]
    #: ``discrepancy_phantom.geometry_error.radial_scale``
    geometry_radial_scale: float


def stage_settings(config: dict[str, Any]) -> StageSettings:
    """The stage's settings from the shipped config's ``discrepancy_phantom`` section."""
    section = config["discrepancy_phantom"]
    return StageSettings(
        analysis_settings(section),
        RefineSettings.from_config(section["fe_runs"]),
        dict(section["mesh_error"]),
        float(section["geometry_error"]["radial_scale"]),
    )


def with_model_error_terms(settings: StageSettings) -> StageSettings:
    """The stage with the mesh and geometry terms on, as the coverage studies state them
    (:data:`tests.phantom.conftest.STUDY_MESH_ERROR`)."""
    return dataclasses.replace(
        settings,
        mesh_error=dict(STUDY_MESH_ERROR),
        geometry_radial_scale=STUDY_GEOMETRY_RADIAL_SCALE,
    )


def stage_analysis(
    folder: Path,
    stage_mesh,
    truth: dict[str, Any],
    settings: StageSettings,
    candidates: tuple[str, ...] | None = None,
    marker_ids: tuple[int, ...] = (1, 2, 3),
    refined_mesh=None,
) -> Analysis:
    """Run the stage on the case files in ``folder`` (module docstring). ``candidates``: the
    config's candidate list (None: all four); ``marker_ids``: the surface markers it compares;
    ``refined_mesh``: the stage mesh ``mesh_error.refinement`` times finer, which the stage's
    mesh error needs when it is on."""
    mesh_error = mesh_error_of(settings.mesh_error, refined_mesh)
    rig = read_cameras(Path(folder) / "markers" / "cameras.yaml")
    params = {**STAGE_PARAMS, "markers": {**STAGE_PARAMS["markers"], "ids": list(marker_ids)}}
    fe = PhantomSettings.from_params(params, apex_marker=APEX_MARKER)
    view = MarkerView.of(rig, fe.marker_camera, fe.marker_depth_axis)
    models, measured = {}, {}
    for case in sorted(truth["apex_motion"]["cases"]):
        tracks = read_marker_tracks(Path(folder) / "markers" / f"case_{case}.csv", rig)
        motion = ApexMotionTable.from_motion(
            fit_apex_motion(tracks, rig, apex_marker=APEX_MARKER, w_cameras=["side"])
        )
        models[case], measured[case] = case_model(
            stage_mesh,
            motion,
            screen_markers(tracks, rig, view, list(marker_ids)),
            fe,
            fe.time_step_s,
            mesh_error=mesh_error,
            geometry_radial_scale=settings.geometry_radial_scale,
        )
    analysis, _ = analyse_on_fe(
        models, measured, phantom_candidates(candidates), settings.analysis, settings.fe_runs
    )
    return analysis


def tissue_motions(
    truth_meshes: TruthMeshes,
    truth: dict[str, Any],
    effect: HiddenEffect,
    cache: dict[str, TissueMotion],
) -> tuple[dict[str, TissueMotion], dict[str, TissueMotion]]:
    """The truth runs of every case with the effect's tissue and with the model's (neo-Hookean,
    base fixed: the same for every seed, kept in ``cache``)."""
    cases = sorted(truth["apex_motion"]["cases"])
    for case in cases:
        if case not in cache:
            cache[case] = tissue_motion(
                truth_meshes, truth, Tissue(float(truth["truth_run"]["shear_modulus_kpa"])), case
            )
    clean = {case: cache[case] for case in cases}
    if effect.tissue.kinematics_free_of_modulus:
        return clean, clean
    return {case: tissue_motion(truth_meshes, truth, effect.tissue, case) for case in cases}, clean


def case_row(
    effect: HiddenEffect, effect_series: list[np.ndarray], analysis: Analysis, settings: Settings
) -> dict[str, Any]:
    """The case's row of the confusion table and its failures (one line each): ``answer_right``
    (verdict and cause), ``value_failure`` (a named candidate's parameter against the hidden
    magnitude, :func:`value_check`); ``effect_series``: the effect in the data, noise SDs
    (:func:`cardiocal.synth.phantom_effects.effect_series_noise_sds`), whose RMS and
    :func:`detection_power` the row keeps."""
    power = (
        detection_power(effect_series, settings.verdict, settings.bootstrap_samples, effect.seed)
        if effect.kind != "none"
        else None
    )
    row: dict[str, Any] = {
        "seed": effect.seed,
        "hidden": effect.kind,
        "truth": effect.truth_value,
        "truth_units": effect.truth_units,
        "details": dict(effect.details),
        "effect_rms": effect_size_noise_sds(effect_series),
        "detection_power": power,
        "detectable": power is None or power >= DETECTION_POWER,
        "verdict": analysis.verdict,
        "cause": analysis.cause,
        "baseline_heldout_rms": analysis.baseline_heldout_rmse,
        "remaining_rms": analysis.remaining_misfit.rms_noise_sds,
        "explained_fraction": analysis.explained_fraction,
        "best_candidate": analysis.best_explained_fraction(),
        "ranking": [
            {
                key: entry.get(key)
                for key in (
                    "name",
                    "heldout_gain_percent",
                    "explained_fraction",
                    "eligible",
                    "lrt_p_value",
                    "extension_on_bound",
                )
            }
            | {"parameters": [(p["name"], p["value"]) for p in entry.get("parameters", [])]}
            for entry in analysis.ranking
            if entry.get("fitted") and entry["name"] != "baseline"
        ],
        "failures": [],
    }
    if analysis.extended is not None:
        (parameter,) = analysis.extension_parameters()
        row.update(
            parameter=parameter["name"],
            units=parameter["units"],
            value=parameter["value"],
            se=parameter["standard_error"],
            gain=analysis.gain_percent,
            gain_ci95=list(analysis.gain_ci95),
        )
    if analysis.discovery is not None:
        row["discovered"] = [term["name"] for term in analysis.discovery.terms]
        row["discovery_gain_percent"] = analysis.discovery.heldout_gain_percent
    row["discovery_matches"] = discovery_matches(effect, row.get("discovered", []))
    wanted = right_verdicts(effect.kind, row["detectable"])
    if analysis.verdict not in wanted or (
        analysis.verdict in ("named", "partial")
        and effect.kind in CANDIDATE_KINDS
        and analysis.cause != effect.kind
    ):
        expected = " or ".join(wanted) + (
            f" {effect.kind}" if effect.kind in CANDIDATE_KINDS else ""
        )
        row["failures"].append(f"{analysis.verdict} ({analysis.cause}), expected {expected}")
    elif analysis.extended is not None and effect.kind in CANDIDATE_KINDS:
        row["value_failure"] = value_check(effect, row["value"], row["se"])
        if row["value_failure"]:
            row["failures"].append(row["value_failure"])
    row["answer_right"] = len(row["failures"]) == (1 if row.get("value_failure") else 0)
    return row


def run_case(
    seed: int,
    truth_meshes: TruthMeshes,
    stage_mesh,
    truth: dict[str, Any],
    folder: Path,
    settings: StageSettings,
    cache: dict[str, TissueMotion],
    candidates: tuple[str, ...] | None = None,
    refined_stage_mesh=None,
) -> dict[str, Any]:
    """Write the case of ``seed`` into ``folder``, run the stage on its files (on ``stage_mesh``,
    its mesh error from ``refined_stage_mesh``) and check it: the row (:func:`case_row`) with the
    wall time of the truth runs and of the stage."""
    start = time.perf_counter()
    frames = frame_times(truth["cameras"], float(truth["apex_motion"]["period_s"]))
    effect = draw_effect(seed, frames, truth_meshes.pad_mm)
    motions, clean = tissue_motions(truth_meshes, truth, effect, cache)
    write_case(folder, truth, effect, motions)
    written = time.perf_counter()
    analysis = stage_analysis(
        folder, stage_mesh, truth, settings, candidates, refined_mesh=refined_stage_mesh
    )
    row = case_row(
        effect, effect_series_noise_sds(truth, effect, motions, clean), analysis, settings.analysis
    )
    row.update(truth_wall_s=written - start, stage_wall_s=time.perf_counter() - written)
    row["wall_s"] = row["truth_wall_s"] + row["stage_wall_s"]
    return row


#: evaluation seeds of the compliance coverage study, none of them used in choosing its method
COVERAGE_SEEDS = range(9000, 9016)
#: seeds of the study on each case's own segmented mesh: the radial study's cases (the same truths,
#: another geometry error) and 16 the mesh and geometry terms were not developed on
SEGMENTED_COVERAGE_SEEDS = range(9000, 9032)
#: the coverage truth's fourth marker, 6 mm above the driven apex plane (as the phantom's marker 4
#: is 10 mm above its own), seen by the top camera at (y, z) mm
COVERAGE_MARKER_4 = {"y": -3.0, "z": -34.0}
#: the stage's mesh is the tube scaled about its axis by 1 + e, e drawn in +-RADIAL_ERROR: a
#: segmentation that puts the boundary a fraction of a voxel off (the shipped segmentation's apex
#: face is 9.6 % too large in area, 4.7 % in radius)
RADIAL_ERROR = 0.04


def coverage_truth(tube_truth: dict[str, Any]) -> dict[str, Any]:
    """The tube truth with a fourth marker near the apex, tracked by the top camera."""
    truth = copy.deepcopy(tube_truth)
    truth["truth_run"]["markers"]["seen_mm"][4] = dict(COVERAGE_MARKER_4)
    truth["cameras"]["tracks"]["top"] = [1, 2, 3, 4]
    return truth


def radial_error(seed: int) -> float:
    """The relative radial error of the stage's mesh in the coverage case of ``seed``."""
    return float(np.random.default_rng([seed, 21]).uniform(-RADIAL_ERROR, RADIAL_ERROR))


def run_coverage_case(
    seed: int,
    truth_meshes: TruthMeshes,
    stage_mesh,
    truth: dict[str, Any],
    folder: Path,
    settings: StageSettings,
    refined_stage_mesh=None,
    segmented: bool = False,
) -> dict[str, Any]:
    """One compliance coverage case (:func:`cardiocal.synth.phantom_effects.draw_compliance_case`):
    the truth on the spring bed (or fixed), its camera files, the stage with ``base_compliance`` as
    its only candidate on its mesh scaled by 1 + :func:`radial_error` (and its refined mesh alike,
    for the stage's mesh error), or with ``segmented`` on both fitted to the case's own
    segmentation of the tube (:func:`tests.phantom.segmented_tube.segmented_tube`); the row holds
    the truth, the geometry error, the verdict, the compliance fit's value, noise-only and witness
    standard errors, its 95 % interval and whether it covers the truth."""
    start = time.perf_counter()
    effect = draw_compliance_case(seed)
    motions = {
        case: tissue_motion(truth_meshes, truth, effect.tissue, case)
        for case in sorted(truth["apex_motion"]["cases"])
    }
    write_case(folder, truth, effect, motions)
    if segmented:
        tube = segmented_tube(seed, folder, stage_mesh, refined_stage_mesh)
        mesh, refined, geometry = tube.mesh, tube.refined, tube.error
    else:
        scale = 1.0 + radial_error(seed)
        mesh = stage_mesh.scaled((scale, scale, 1.0))
        refined = (
            None if refined_stage_mesh is None else refined_stage_mesh.scaled((scale, scale, 1.0))
        )
        geometry = {"radial_error": scale - 1.0}
    analysis = stage_analysis(
        folder,
        mesh,
        truth,
        settings,
        ("base_compliance",),
        marker_ids=(1, 2, 3, 4),
        refined_mesh=refined,
    )
    (entry,) = [e for e in analysis.ranking if e["name"] == "base_compliance"]
    return coverage_row(seed, effect, analysis, entry, start, **geometry)


def coverage_row(seed: int, effect, analysis, entry: dict, start_s: float, **case) -> dict:
    """A coverage study's row: the seed, the truth, ``case``'s own columns, the verdict and the
    interval of ``entry`` against the truth (:func:`interval_row`); ``stated``: the stage reports
    the interval (the cause named or partial)."""
    row = {
        "seed": seed,
        "truth_mm": effect.truth_value,
        **case,
        "verdict": analysis.verdict,
        "cause": analysis.cause,
        "stated": analysis.cause == "base_compliance",
        "wall_s": time.perf_counter() - start_s,
    }
    row.update(interval_row(entry, effect.truth_value))
    return row


def interval_row(entry: dict[str, Any], truth_mm: float) -> dict[str, Any]:
    """A coverage row's interval keys from a fitted ranking ``entry`` of one parameter (none when
    it was not fitted): its value, noise-only and witness standard errors (mm), its 95 % interval,
    whether it covers ``truth_mm`` and whether +-1.96 noise-only SEs would."""
    if not entry.get("fitted"):
        return {}
    (parameter,) = entry["parameters"]
    low, high = parameter["ci95"]
    return {
        "value_mm": parameter["value"],
        "noise_se_mm": parameter["standard_error"],
        "witness_se_mm": parameter["model_error_standard_error"],
        "ci95_mm": [low, high],
        "covered": bool(low <= truth_mm <= high),
        "noise_only_covered": bool(
            abs(parameter["value"] - truth_mm) <= 1.96 * parameter["standard_error"]
        ),
    }


def format_row(row: dict[str, Any]) -> str:
    """One line: seed, kind and truth, verdict and cause, recovered value, held-out RMS, wall
    time."""
    value = f" {row['parameter']} = {row['value']:.4g} +- {row['se']:.2g}" if "value" in row else ""
    found = (
        (
            f" discovered {row['discovered'][:3]} (gain {row['discovery_gain_percent']:.0f} %, "
            f"form {'matches' if row['discovery_matches'] else 'differs'})"
        )
        if row.get("discovered")
        else ""
    )
    status = "FAIL " + "; ".join(row["failures"]) if row["failures"] else "ok"
    power = "" if row["detection_power"] is None else f", power {row['detection_power']:.2f}"
    return (
        f"seed {row['seed']:4d} {row['hidden']:19s} truth {row['truth']:8.4g} "
        f"{row['truth_units']:3s} (effect {row['effect_rms']:.2f} SD{power}) -> "
        f"{row['verdict']:11s} {row['cause']:19s}{value} | baseline "
        f"{row['baseline_heldout_rms']:.2f} SD, after {row['remaining_rms']:.2f} SD{found} | "
        f"{row['wall_s']:.0f} s {status}"
    )
