"""Test oracle of the 0D family's hidden effects: a case run as a user would run it.

:func:`run_case` writes a seeded case of :mod:`cardiocal.synth.cavity_effects` (another ventricle,
one effect or none, integrated by the independent event-driven code), reads the files back with
the project's reader, calibrates the 0D model on them with the config's ``cavity0d.calibration``
(as workflow/scripts/calibrate_cavity0d.py does), runs the stage (``analyse_cavity``) from the
calibrated values and checks the right answer of the verdict contract (:func:`check`):
- an effect with a candidate's physics: verdict ``named`` or ``partial`` with that candidate as the
  cause;
- an effect that is not a candidate: ``unexplained`` or ``partial`` (never ``none``, never
  ``named``);
- no effect: ``none``.
An effect the baseline family absorbs may also be answered ``none``, as in the fibre's oracle
(tests/discrepancy/hidden_fiber.py): :func:`noise_free_misfit` refits the baseline, on every
condition and on each fold, to the case's noise-free recording and measures its held-out misfit
beyond the parameters' error in the noisy data's noise SDs; within the stage's tolerance
(sqrt((1 + tolerance)^2 - 1) = 0.46 noise SDs for the shipped 0.1) no method can tell the effect
from none with this baseline and this recording. It is computed only for a hidden effect answered
``none``.
The oracle checks no parameter's magnitude against the effect's: the hidden forms (an exponential
sac, a quadratic drag, an orifice law) have no single value in the candidates' linear or quadratic
terms. A row holds the seed, kind, the effect's parameters, verdict, cause, the baseline's held-out
RMS in noise SDs, the wall time and the failed checks (``failures``); :func:`confusion` and
:func:`scores` tabulate rows against the targets (:data:`TARGETS`).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from cardiocal.calibrate.cavity import PVCalibrationSettings, calibrate_pv_loop
from cardiocal.calibrate.pv_data import read_pv_loop
from cardiocal.discrepancy.cavity0d import (
    CavityAnalysis,
    CavityDiscrepancySettings,
    CavityProblem,
    analyse_cavity,
)
from cardiocal.discrepancy.selection import fit, held_out
from cardiocal.muscle.config import law_from_config
from cardiocal.synth.cavity_effects import (
    CANDIDATE_KINDS,
    KINDS,
    OUT_OF_LIST_KINDS,
    HiddenCavityCase,
    draw_case,
    simulate_case,
    write_case,
)
from cardiocal.synth.cavity_truth import EventLoop

#: the targets: share of right answers by group of kinds (as the fibre's)
TARGETS = {"candidate": 0.95, "out_of_list": 0.90, "none": 0.95}


def run_case(
    seed: int, config: Mapping[str, Any], folder: Path, kind: str | None = None
) -> tuple[dict, CavityAnalysis]:
    """Write, read, calibrate and analyse the case of ``seed``; returns its row and the analysis."""
    started = time.perf_counter()
    case = draw_case(seed, config, kind)
    beat = simulate_case(case)
    loop_csv, subject_yaml = write_case(case, folder, beat)
    recording = read_pv_loop(loop_csv, subject_yaml)
    section = config["cavity0d"]
    law = law_from_config(config["fiber"]["law"], "config", "fiber.law")
    calibration = calibrate_pv_loop(
        recording, section, law, PVCalibrationSettings.from_config(section), "config"
    )
    settings = CavityDiscrepancySettings.from_config(
        config["discrepancy_cavity0d"], section, "config"
    )
    result = analyse_cavity(recording, section, law, calibration.values, settings)
    a = result.analysis
    row = {
        "seed": seed,
        "kind": case.kind,
        "effect": case.effect,
        "verdict": a.verdict,
        "cause": a.cause,
        "baseline_heldout_rms_noise_sds": a.baseline_misfit.rms_noise_sds,
    }
    row["absorbed_within_sds"] = settings.selection.verdict.structured_rms_within_noise
    if a.verdict == "none" and case.kind != "none":
        row["noise_free_misfit_sds"] = noise_free_misfit(case, beat, result, folder / "noise_free")
    row["wall_s"] = time.perf_counter() - started
    row["failures"] = check(row)
    return row, result


def noise_free_misfit(
    case: HiddenCavityCase, beat: EventLoop, result: CavityAnalysis, folder: Path
) -> float:
    """Held-out RMS, beyond the fitted parameters' error and in the noisy recording's noise SDs, of
    the baseline refitted to the case's noise-free recording from the same start (module
    docstring): what of the effect the baseline family cannot absorb."""
    noisy = result.problem
    clean_case = dataclasses.replace(
        case, catheter={**case.catheter, "volume_noise_sd_m3": 0.0, "pressure_noise_sd_pa": 0.0}
    )
    recording = read_pv_loop(*write_case(clean_case, folder, beat))
    problem = CavityProblem(recording, noisy.cavity, noisy.law, noisy.start, noisy.settings)
    problem.noise_sd, problem.pressure_noise_sd_pa, problem.volume_noise_sd_ml = (
        noisy.noise_sd,
        noisy.pressure_noise_sd_pa,
        noisy.volume_noise_sd_ml,
    )
    whole = fit(problem, None, problem.conditions, noisy.settings.selection)
    return held_out(problem, None, noisy.settings.selection, whole).adjusted_rms


def check(row: Mapping[str, Any]) -> list[str]:
    """The verdict contract of the module docstring: the failed checks (empty if right)."""
    kind, verdict, cause = row["kind"], row["verdict"], row["cause"]
    if kind == "none":
        return [] if verdict == "none" else [f"no effect, verdict {verdict} ({cause})"]
    if (
        verdict == "none"
        and row.get("noise_free_misfit_sds") is not None
        and row["noise_free_misfit_sds"] <= row["absorbed_within_sds"]
    ):
        return []  # absorbed by the baseline: no method can tell it from none
    if kind in CANDIDATE_KINDS:
        right = verdict in ("named", "partial") and cause == CANDIDATE_KINDS[kind]
        return (
            []
            if right
            else [f"{kind}: verdict {verdict}, cause {cause}, expected {CANDIDATE_KINDS[kind]}"]
        )
    assert kind in OUT_OF_LIST_KINDS
    return (
        []
        if verdict in ("unexplained", "partial")
        else [f"{kind} (no candidate): verdict {verdict} ({cause})"]
    )


def group(kind: str) -> str:
    return (
        "none" if kind == "none" else ("out_of_list" if kind in OUT_OF_LIST_KINDS else "candidate")
    )


def confusion(rows: Sequence[Mapping[str, Any]]) -> dict[str, dict[str, int]]:
    """Hidden kind -> cause -> count."""
    table: dict[str, dict[str, int]] = {kind: {} for kind in KINDS}
    for row in rows:
        table[row["kind"]][row["cause"]] = table[row["kind"]].get(row["cause"], 0) + 1
    return {kind: counts for kind, counts in table.items() if counts}


def scores(rows: Sequence[Mapping[str, Any]]) -> dict[str, dict[str, Any]]:
    """Right answers by group of kinds against :data:`TARGETS`."""
    out = {}
    for name, target in TARGETS.items():
        mine = [row for row in rows if group(row["kind"]) == name]
        right = sum(not row["failures"] for row in mine)
        share = right / len(mine) if mine else None
        out[name] = {
            "cases": len(mine),
            "right": right,
            "share": share,
            "target": target,
            "met": share is not None and share >= target,
        }
    return out


def format_row(row: Mapping[str, Any]) -> str:
    effect = ", ".join(f"{k} {v:.3g}" for k, v in row["effect"].items()) or "-"
    mark = "ok" if not row["failures"] else "WRONG: " + "; ".join(row["failures"])
    if row.get("noise_free_misfit_sds") is not None:
        mark += (
            f" (noise-free misfit {row['noise_free_misfit_sds']:.2f} "
            f"SDs, absorbed within {row['absorbed_within_sds']:.2f})"
        )
    return (
        f"seed {row['seed']} {row['kind']} ({effect}): {row['verdict']} {row['cause']}, "
        f"baseline {row['baseline_heldout_rms_noise_sds']:.3g} SDs, {row['wall_s']:.0f} s, {mark}"
    )
