"""Test oracle of the fibre family's hidden effects: a case run as a user would run it.

:func:`run_case` writes a seeded case of :mod:`cardiocal.synth.papillary_effects` (another muscle,
one effect or none, written independently of the stage), reads the files back with the project's
reader, calibrates the fibre from the config's initial law with the config's ``fiber`` settings
(as workflow/scripts/calibrate_fiber.py does), runs the stage (``analyse_fiber``) on the
calibrated law and checks the right answer of the verdict contract (:func:`check`):
- a candidate's physics: verdict ``named`` or ``partial`` with that candidate as the cause, and its
  parameter of the effect's sign and within a factor :data:`PLAUSIBLE_FACTOR` of the effect's size
  in the candidate's terms (:data:`CANDIDATE_PARAMETER`, from
  :meth:`~cardiocal.synth.papillary_effects.HiddenEffect.equivalent`);
- an effect that is not a candidate: ``unexplained`` or ``partial``;
- no effect: ``none``.
An effect the baseline family absorbs may also be answered ``none``: :func:`noise_free_misfit`
fits the baseline, on every condition and on each fold, to the case's noise-free recording and
measures its held-out misfit beyond the parameters' error (the stage's statistic, with the noisy
data's noise SDs); if that is within the stage's tolerance (sqrt((1 + tolerance)^2 - 1) = 0.46
noise SDs for the shipped 0.1) no method can tell the effect from none in this protocol with this
baseline, however long the recording (as the phantom's oracle allows ``none`` for an effect whose
own RMS in the data is within it). It is computed only for a case answered ``none``.
A row of a case holds the seed, kind, truth, verdict, cause, the baseline's held-out RMS in noise
SDs, the wall time and the failed checks; :func:`confusion` tabulates rows (hidden kind against
cause, and against verdict) and :func:`scores` compares them with the targets (:data:`TARGETS`).

:func:`injected_case` is the opposite, an *identifiability* case for unit tests of what the stage
reports: the shipped truth's law with the stage's own candidate injected, and that law handed to
the stage. It measures nothing about discovery.
"""

from __future__ import annotations

import dataclasses
import time
import traceback
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from cardiocal.calibrate.fiber import CalibrationSettings, calibrate
from cardiocal.calibrate.papillary_data import PapillaryData, read_papillary
from cardiocal.discrepancy.fiber import (
    FiberDiscrepancySettings,
    FiberProblem,
    analyse_fiber,
    fiber_candidates,
    series_noise_sd,
)
from cardiocal.discrepancy.selection import fit, held_out
from cardiocal.muscle.config import law_from_config
from cardiocal.muscle.laws import MuscleLaw
from cardiocal.reduced.fiber1d import Fiber
from cardiocal.synth.papillary_effects import (
    CANDIDATE_KINDS,
    KINDS,
    SHORT_SIGNAL,
    HiddenCase,
    Signal,
    draw_case,
    record_protocol,
    simulate_case,
    write_case,
    write_recording,
)

#: candidate -> (its parameter, the effect's size in its terms from HiddenEffect.equivalent):
#: tangent Es (1 + 2 stiffening e_s) against Es exp(b e_s) ~ Es (1 + b e_s) gives stiffening ~ b / 2
CANDIDATE_PARAMETER: dict[str, tuple[str, Callable[[Mapping[str, float]], float]]] = {
    "preload_dependent_relaxation": ("delay_s_per_strain", lambda eq: eq["delay_per_strain_s"]),
    "series_elastic_nonlinearity": ("stiffening", lambda eq: 0.5 * eq["tangent_slope"]),
    "transducer_lag": ("lag_s", lambda eq: eq["delay_s"]),
    "length_dependent_activation": ("sensitivity", lambda eq: eq["log_sensitivity"]),
}
#: a named candidate's parameter is plausible within this factor of the effect's size in its terms
#: (the forms differ: a saturating delay with a slower release, an exponential against a quadratic
#: energy, two poles against one, a Hill function against an exponential)
PLAUSIBLE_FACTOR = 3.0
#: the targets: share of right answers by group of kinds
TARGETS = {"candidate": 0.95, "out_of_list": 0.90, "none": 0.95}


def noise_free_misfit(
    case: HiddenCase,
    data: PapillaryData,
    law: MuscleLaw,
    settings: FiberDiscrepancySettings,
    folder: Path,
) -> float:
    """Held-out RMS, beyond the fitted parameters' error and in the noisy ``data``'s noise SDs, of
    the baseline (``law`` with the stage's base parameters refitted) on the case's noise-free
    recording (module docstring): what of the effect the baseline family cannot absorb."""
    clean_csv, clean_yaml = write_recording(
        folder,
        simulate_case(case),
        case.specimen,
        {"length_sd_mm": 0.0, "force_sd_mn": 0.0},
        case.sample_rate_hz,
        np.random.default_rng(0),
        f"noise-free recording, seed {case.seed}",
    )
    problem = FiberProblem(read_papillary(clean_csv, clean_yaml), law, settings)
    problem.noise_sd = series_noise_sd(data)
    whole = fit(problem, None, problem.conditions, settings.selection)
    return held_out(problem, None, settings.selection, whole).adjusted_rms


def right_verdicts(kind: str) -> tuple[str, ...]:
    if kind == "none":
        return ("none",)
    return ("named", "partial") if kind in CANDIDATE_KINDS else ("unexplained", "partial")


def verdict_of(analysis) -> tuple[str, str]:
    """(verdict, cause) of an analysis; before the open-world verdict (no ``verdict`` attribute) a
    named cause counts as ``named`` and nothing named as ``none``."""
    if hasattr(analysis, "verdict"):
        return analysis.verdict, analysis.cause
    return ("named", analysis.cause) if analysis.cause else ("none", "none")


def stage_settings(config: Mapping[str, Any], **selection: Any) -> FiberDiscrepancySettings:
    """The config's ``discrepancy_fiber`` settings, with ``selection`` fields replaced (e.g.
    ``bootstrap_samples``)."""
    settings = FiberDiscrepancySettings.from_config(
        config["discrepancy_fiber"], "config/config.yaml"
    )
    return (
        dataclasses.replace(
            settings, selection=dataclasses.replace(settings.selection, **selection)
        )
        if selection
        else settings
    )


def calibrated_data(
    csv_path: Path, yaml_path: Path, config: Mapping[str, Any]
) -> tuple[PapillaryData, Any]:
    """A case's files read back and calibrated from the config's ``fiber`` section, as a user's run
    does."""
    data = read_papillary(csv_path, yaml_path)
    fiber = config["fiber"]
    return data, calibrate(
        data,
        law_from_config(fiber["law"], "config/config.yaml", "fiber.law"),
        CalibrationSettings.from_config(fiber),
    )


def run_case(
    seed: int,
    section: Mapping[str, Any],
    config: Mapping[str, Any],
    folder: Path,
    signal: Signal = SHORT_SIGNAL,
    kind: str | None = None,
    settings: FiberDiscrepancySettings | None = None,
) -> dict[str, Any]:
    """One case through calibration and stage, checked (module docstring). An exception in the
    calibration or the stage is the row's verdict ``error`` (a failure)."""
    start = time.perf_counter()
    case = draw_case(seed, section, signal, kind)
    truth = case.truth()
    row: dict[str, Any] = {
        "seed": seed,
        "kind": case.effect.kind,
        "truth": {"parameters": truth["parameters"], "equivalent": truth["equivalent"]},
        "signal": dataclasses.asdict(signal),
    }
    csv_path, yaml_path = write_case(case, folder)
    row["synth_s"] = time.perf_counter() - start
    stage = settings or stage_settings(config)
    try:
        data, calibrated = calibrated_data(csv_path, yaml_path, config)
        row["calibration_residual_sd"] = calibrated.joint.residual_sd
        row["calibration_s"] = time.perf_counter() - start - row["synth_s"]
        result = analyse_fiber(data, calibrated.law, stage)
    except Exception as error:  # noqa: BLE001 - a case that cannot be run is a row of the table
        row.update(
            verdict="error",
            cause="error",
            wall_s=time.perf_counter() - start,
            failures=[f"{type(error).__name__}: {error}"],
            traceback=traceback.format_exc(),
        )
        return row
    analysis = result.analysis
    row["verdict"], row["cause"] = verdict_of(analysis)
    row["baseline_heldout_rms_sds"] = analysis.baseline_heldout_rmse
    row["extended_heldout_rms_sds"] = analysis.extended_heldout_rmse
    row["gain_percent"] = analysis.gain_percent
    row["explained_fraction"] = getattr(analysis, "explained_fraction", None)
    remaining = getattr(analysis, "remaining_misfit", None)
    row["remaining_rms_sds"] = None if remaining is None else remaining.rms_noise_sds
    discovery = getattr(analysis, "discovery", None)
    row["discovery"] = (
        None
        if discovery is None
        else {
            "terms": [t["name"] for t in discovery.terms],
            "heldout_gain_percent": discovery.heldout_gain_percent,
        }
    )
    row["parameters"] = analysis.extension_parameters()
    row["sentence"] = result.sentence()
    row["ranking"] = [
        {
            k: entry.get(k)
            for k in ("name", "score", "heldout_gain_percent", "explained_fraction", "lrt_p_value")
        }
        for entry in analysis.ranking
    ]
    row["absorbed_within_sds"] = stage.selection.verdict.structured_rms_within_noise
    if row["verdict"] == "none" and case.effect.kind != "none":
        row["noise_free_misfit_sds"] = noise_free_misfit(
            case, data, calibrated.law, stage, folder / "noise_free"
        )
    row["wall_s"] = time.perf_counter() - start
    row["failures"] = check(row)
    return row


def check(row: Mapping[str, Any]) -> list[str]:
    """The failed checks of a case's row (empty: the right answer)."""
    kind, verdict, cause = row["kind"], row["verdict"], row["cause"]
    failures = []
    if verdict == "none" and row.get("noise_free_misfit_sds", np.inf) <= row.get(
        "absorbed_within_sds", 0.0
    ):
        return failures  # the baseline absorbs the effect (module docstring)
    if verdict not in right_verdicts(kind):
        failures.append(
            f"verdict {verdict} (cause {cause}), expected {' or '.join(right_verdicts(kind))}"
        )
    if kind in CANDIDATE_KINDS and verdict in ("named", "partial"):
        if cause != kind:
            failures.append(f"cause {cause}, expected {kind}")
        else:
            name, size = CANDIDATE_PARAMETER[kind]
            expected = size(row["truth"]["equivalent"])
            (fitted,) = [p for p in row["parameters"] if p["name"] == name]
            ratio = fitted["value"] / expected
            if not 1.0 / PLAUSIBLE_FACTOR <= ratio <= PLAUSIBLE_FACTOR:
                failures.append(
                    f"{name} = {fitted['value']:.4g} +- {fitted['standard_error']:.2g}, the "
                    f"effect's size in its terms {expected:.4g} (ratio {ratio:.2g})"
                )
    return failures


def group(kind: str) -> str:
    return "none" if kind == "none" else ("candidate" if kind in CANDIDATE_KINDS else "out_of_list")


def confusion(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Counts of hidden kind (rows, :data:`KINDS`) against the cause the stage gave and against its
    verdict."""
    causes = ["none", "unexplained", *CANDIDATE_KINDS] + sorted(
        {r["cause"] for r in rows} - {"none", "unexplained", *CANDIDATE_KINDS}
    )
    verdicts = ["none", "named", "partial", "unexplained"] + sorted(
        {r["verdict"] for r in rows} - {"none", "named", "partial", "unexplained"}
    )
    by_cause = np.zeros((len(KINDS), len(causes)), dtype=int)
    by_verdict = np.zeros((len(KINDS), len(verdicts)), dtype=int)
    for r in rows:
        by_cause[KINDS.index(r["kind"]), causes.index(r["cause"])] += 1
        by_verdict[KINDS.index(r["kind"]), verdicts.index(r["verdict"])] += 1
    return {
        "kinds": list(KINDS),
        "causes": causes,
        "by_cause": by_cause.tolist(),
        "verdicts": verdicts,
        "by_verdict": by_verdict.tolist(),
    }


def scores(rows: Sequence[Mapping[str, Any]]) -> dict[str, dict[str, Any]]:
    """Share of right answers by group (candidates, out-of-list effects, none) against
    :data:`TARGETS`."""
    out = {}
    for name, target in TARGETS.items():
        mine = [r for r in rows if group(r["kind"]) == name]
        right = sum(not r["failures"] for r in mine)
        out[name] = {
            "cases": len(mine),
            "right": right,
            "share": right / len(mine) if mine else None,
            "target": target,
            "met": bool(mine) and right / len(mine) >= target,
        }
    return out


def format_row(row: Mapping[str, Any]) -> str:
    """One line a case: kind, truth, verdict and cause, the named parameter, baseline held-out RMS,
    wall time."""
    truth = (
        ", ".join(
            f"{k} {v:.3g}"
            for k, v in {**row["truth"]["parameters"], **row["truth"]["equivalent"]}.items()
        )
        or "-"
    )
    named = "; ".join(
        f"{p['name']} {p['value']:.3g} +- {p['standard_error']:.2g}"
        for p in row.get("parameters", [])
    )
    rms = row.get("baseline_heldout_rms_sds")
    status = "ok" if not row["failures"] else "FAIL " + "; ".join(row["failures"])
    absorbed = (
        f" | noise-free misfit {row['noise_free_misfit_sds']:.2f} SDs"
        if "noise_free_misfit_sds" in row
        else ""
    )
    return (
        f"seed {row['seed']:4d} {row['kind']:29s} [{truth}] -> {row['verdict']:11s} "
        f"{row['cause']:29s} {named} | baseline held-out {'-' if rms is None else f'{rms:.2f}'} "
        f"SDs{absorbed} | {row['wall_s']:.0f} s | {status}"
    )


def format_confusion(table: Mapping[str, Any]) -> str:
    """Both tables of :func:`confusion` as text (columns numbered; the legend below)."""
    lines = []
    for key, columns in (("by_cause", table["causes"]), ("by_verdict", table["verdicts"])):
        width = max(len(k) for k in table["kinds"]) + 2
        lines.append(
            f"hidden \\ {key[3:]}".ljust(width)
            + "".join(f"{k + 1:>5d}" for k in range(len(columns)))
        )
        lines += [
            kind.ljust(width) + "".join(f"{c:5d}" for c in counts)
            for kind, counts in zip(table["kinds"], table[key], strict=True)
        ]
        lines.append("  " + ", ".join(f"{k + 1} {name}" for k, name in enumerate(columns)))
    return "\n".join(lines)


def injected_case(
    section: Mapping[str, Any],
    folder: Path,
    cause: str,
    value: float,
    signal: Signal = SHORT_SIGNAL,
    seed: int = 1,
) -> tuple[PapillaryData, MuscleLaw]:
    """The identifiability case (module docstring): the ``papillary`` section's base law
    (data/truth/truth.yaml) with the stage's candidate ``cause`` at ``value`` (0: the base law), on
    the section's fibre and time step, recorded in the shipped order (each preload's isometric
    twitch, then its afterloads ascending), written with the section's noise (drawn from ``seed``)
    and read back; returns the data and the base law."""
    law = law_from_config(section["law"], "data/truth/truth.yaml", "papillary.law")
    candidate = fiber_candidates()[cause]
    (parameter,) = candidate.parameters

    def values(count: int) -> dict[str, np.ndarray]:
        return {parameter.name: np.full(count, value)}

    specimen = section["specimen"]
    fiber = Fiber(
        specimen["length_mm"] * 1e-3,
        specimen["radius_mm"] * 1e-3,
        int(section["elements"]),
        float(section["density_kg_m3"]),
    )
    preloads = [section["preloads_mn"][name] * 1e-3 for name in ("high", "low")]
    order = [
        (p, f)
        for p in range(len(preloads))
        for f in (None, *range(len(signal.afterload_fractions)))
    ]
    recording = record_protocol(
        lambda members: candidate.extend_law(law, values(members.size)),
        lambda time_s, force_n: candidate.record_force(time_s, force_n, values(force_n.shape[0])),
        fiber,
        preloads,
        order,
        signal,
        float(section["simulation_time_step_s"]),
    )
    rng = np.random.default_rng(seed)
    csv_path, yaml_path = write_recording(
        folder,
        recording,
        specimen,
        section["noise"],
        float(section["sample_rate_hz"]),
        rng,
        f"identifiability case, {cause} = {value:g}",
    )
    return read_papillary(csv_path, yaml_path), law


#: evaluation seeds of the fibre's coverage study, none of them used in choosing its method
#: (9100-9139 served in choosing it, the re-clamp guard ``discrepancy_fiber.reclamp_guard_s``
#: included): 9140-9179, and the 30 clean seeds of 9180-9299 (ten clean cases alone cannot tell a
#: rate of 5 % of intervals excluding 0 from one of 10 %)
COVERAGE_SEEDS = (*range(9140, 9180), *range(9180, 9300, 4))


def run_coverage_case(
    seed: int,
    section: Mapping[str, Any],
    config: Mapping[str, Any],
    folder: Path,
    signal: Signal = SHORT_SIGNAL,
) -> dict[str, Any]:
    """One coverage case of the fibre's relaxation-delay interval: another muscle with a linear
    preload-dependent delay of its activation (``linear_relaxation_delay``; every fourth seed
    none), calibrated from the config's ``fiber`` section and analysed with
    ``preload_dependent_relaxation`` as the only candidate. The row holds the truth, the verdict,
    the fitted delay with its noise-only and witness standard errors and its 95 % interval, and
    whether the interval covers the truth (0 for a clean case)."""
    start = time.perf_counter()
    kind = "none" if seed % 4 == 0 else "linear_relaxation_delay"
    case = draw_case(seed, section, signal, kind)
    truth = case.truth()["equivalent"].get("delay_per_strain_s", 0.0)
    csv_path, yaml_path = write_case(case, folder)
    stage = dataclasses.replace(
        stage_settings(config), candidates=("preload_dependent_relaxation",)
    )
    data, calibrated = calibrated_data(csv_path, yaml_path, config)
    analysis = analyse_fiber(data, calibrated.law, stage).analysis
    (entry,) = [e for e in analysis.ranking if e["name"] == "preload_dependent_relaxation"]
    row: dict[str, Any] = {
        "seed": seed,
        "kind": kind,
        "truth": truth,
        "verdict": analysis.verdict,
        "cause": analysis.cause,
        "stated": analysis.cause == "preload_dependent_relaxation",
        "fit_status": entry.get("fit_status"),
    }
    if entry.get("fitted"):
        (parameter,) = entry["parameters"]
        low, high = parameter["ci95"]
        row.update(
            value=parameter["value"],
            noise_se=parameter["standard_error"],
            witness_se=parameter["model_error_standard_error"],
            ci95=[low, high],
            covered=bool(low <= truth <= high),
        )
        row["noise_only_covered"] = bool(
            abs(parameter["value"] - truth) <= 1.96 * parameter["standard_error"]
        )
    row["wall_s"] = time.perf_counter() - start
    return row
