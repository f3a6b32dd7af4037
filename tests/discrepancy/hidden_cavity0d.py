"""Test oracle of the 0D family's hidden effects (issue 21): a case run as a user would run it.

:func:`run_case` writes a seeded case of :mod:`cardiocal.synth.cavity_effects` (another ventricle,
one effect or none, integrated by the independent event-driven code), reads the files back with
the project's reader, calibrates the 0D model on them with the config's ``cavity0d.calibration``
(as workflow/scripts/calibrate_cavity0d.py does), runs the stage (``analyse_cavity``) from the
calibrated values and checks the right answer of the verdict contract (:func:`check`):
- an effect with a candidate's physics: verdict ``named`` or ``partial`` with that candidate as the cause;
- an effect that is not a candidate: ``unexplained`` or ``partial`` (never ``none``, never ``named``);
- no effect: ``none``.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from cardiocal.calibrate.cavity import PVCalibrationSettings, calibrate_pv_loop
from cardiocal.calibrate.pv_data import read_pv_loop
from cardiocal.discrepancy.cavity0d import CavityAnalysis, CavityDiscrepancySettings, analyse_cavity
from cardiocal.muscle.config import law_from_config
from cardiocal.synth.cavity_effects import CANDIDATE_KINDS, OUT_OF_LIST_KINDS, draw_case, write_case


def run_case(seed: int, config: Mapping[str, Any], folder: Path, kind: str | None = None) -> tuple[dict, CavityAnalysis]:
    """Write, read, calibrate and analyse the case of ``seed``; returns its row and the analysis."""
    started = time.perf_counter()
    case = draw_case(seed, config, kind)
    loop_csv, subject_yaml = write_case(case, folder)
    recording = read_pv_loop(loop_csv, subject_yaml)
    section = config["cavity0d"]
    law = law_from_config(config["fiber"]["law"], "config", "fiber.law")
    calibration = calibrate_pv_loop(recording, section, law, PVCalibrationSettings.from_config(section), "config")
    settings = CavityDiscrepancySettings.from_config(config["discrepancy_cavity0d"], section, "config")
    result = analyse_cavity(recording, section, law, calibration.values, settings)
    a = result.analysis
    row = {
        "seed": seed,
        "kind": case.kind,
        "effect": case.effect,
        "verdict": a.verdict,
        "cause": a.cause,
        "baseline_heldout_rms_noise_sds": a.baseline_misfit.rms_noise_sds,
        "wall_time_s": time.perf_counter() - started,
    }
    row["failed"] = check(row)
    return row, result


def check(row: Mapping[str, Any]) -> list[str]:
    """The verdict contract of the module docstring: the failed checks (empty if right)."""
    kind, verdict, cause = row["kind"], row["verdict"], row["cause"]
    if kind == "none":
        return [] if verdict == "none" else [f"no effect, verdict {verdict} ({cause})"]
    if kind in CANDIDATE_KINDS:
        right = verdict in ("named", "partial") and cause == CANDIDATE_KINDS[kind]
        return [] if right else [f"{kind}: verdict {verdict}, cause {cause}, expected {CANDIDATE_KINDS[kind]}"]
    assert kind in OUT_OF_LIST_KINDS
    return [] if verdict in ("unexplained", "partial") else [f"{kind} (no candidate): verdict {verdict} ({cause})"]
