"""Hidden effects for testing the phantom discrepancy stage (issue 9).

A seeded draw picks one of the phantom's candidate causes, or none, with a magnitude a lab could
meet, runs the truth model with that effect and writes the camera data in the documented formats
(``markers/cameras.yaml``, ``markers/case_<X>.csv``). The stage under test sees only those files.

Under the kinematic drive the material law hardly shows in the markers: C2 / C1 = 1.5 moves them
by at most 0.04 mm against 0.1 mm of camera noise (measured on the test tube), so a stiffening
may honestly go undetected; the tests accept "no significant discrepancy" for it, never another
cause.

    base_compliance       compliance mu / k in [4, 15] mm (k from 2.5 to 9 kPa/mm at mu = 36.75 kPa)
    material_stiffening   Yeoh C2 / C1 in [1.0, 2.0]
    marker_time_offset    time stamps of the marker camera late or early by 8-25 ms
    camera_scale          the marker camera's scale off by 3-8 %, either way

:func:`run_hidden_case` writes one seeded case and runs the stage on the files (apex motion fitted
from the tracks, the sweep simulated, :func:`cardiocal.discrepancy.analyse`); :func:`check_hidden_case`
applies issue 9's checks and gives the case's row for :mod:`cardiocal.discrepancy.confusion`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from cardiocal.discrepancy.phantom import FE_CANDIDATES, build_problem, physics
from cardiocal.discrepancy.selection import Analysis, Settings, analyse
from cardiocal.fe import Options
from cardiocal.motion import fit_apex_motion, read_cameras, read_marker_tracks
from cardiocal.motion.store import ApexMotionTable
from cardiocal.phantom.stage import PhantomSettings
from cardiocal.synth.markers import case_rows, frame_times, write_cameras_yaml, write_tracks_csv
from cardiocal.synth.truth_run import truth_displacement

EFFECT_RANGES = {
    "base_compliance": (4.0, 15.0, False),
    "material_stiffening": (1.0, 2.0, False),
    "marker_time_offset": (0.008, 0.025, True),
    "camera_scale": (0.03, 0.08, True),
}
#: the draw cycles through the effects and "none" so every seed set covers all of them
EFFECT_ORDER = (None, "base_compliance", "material_stiffening", "marker_time_offset", "camera_scale")
#: labels of the confusion matrix (:func:`cardiocal.discrepancy.confusion.confusion_matrix`)
LABELS = tuple(effect or "none" for effect in EFFECT_ORDER)
#: relative tolerance added to the 3 standard errors of the recovered parameter: the surrogate's
#: interpolation between sweep values and the tube's discretisation are not in the standard error
SURROGATE_TOLERANCE = 0.05


def draw_effect(seed: int) -> tuple[str | None, float]:
    """The hidden effect of test ``seed`` and its magnitude."""
    effect = EFFECT_ORDER[seed % len(EFFECT_ORDER)]
    if effect is None:
        return None, 0.0
    low, high, signed = EFFECT_RANGES[effect]
    rng = np.random.default_rng([seed, 7])
    value = float(rng.uniform(low, high))
    return effect, value * float(rng.choice([-1.0, 1.0])) if signed else value


def write_phantom_data(mesh, truth: dict[str, Any], raw_dir: Path, seed: int, effect: str | None, value: float, options: Options = Options()) -> list[Path]:
    """Camera data of every case with the hidden effect (module docstring); the base is fixed
    unless the effect is ``base_compliance``."""
    mu = float(truth["truth_run"]["shear_modulus_kpa"])
    material, base = physics(effect if effect in FE_CANDIDATES else None, value, mu)
    apex = int(truth["apex_motion"]["apex_marker"])
    frames = frame_times(truth["cameras"], float(truth["apex_motion"]["period_s"]))
    written = [raw_dir / "markers" / "cameras.yaml"]
    write_cameras_yaml(written[0], truth["cameras"], truth["apex_plane"])
    for index, case in enumerate(sorted(truth["apex_motion"]["cases"])):
        references, displacement, ids = truth_displacement(mesh, truth, case, material, base, options)
        physical = np.clip(frames - value, frames[0], frames[-1]) if effect == "marker_time_offset" else frames
        seen = displacement(physical) * (1.0 + value if effect == "camera_scale" else 1.0)
        positions = {marker: references[marker] + seen[:, i] for i, marker in enumerate(ids) if marker != apex}
        path = raw_dir / "markers" / f"case_{case}.csv"
        write_tracks_csv(path, case_rows(truth, case, seed, index, positions))
        written.append(path)
    return written


def run_hidden_case(mesh, truth: dict[str, Any], folder: Path, seed: int, stage_params: dict[str, Any], apex_marker: int, grid: dict[str, list[float]], settings: Settings, options: Options = Options(progress=False)) -> tuple[str | None, float, Analysis]:
    """Write the case of ``seed`` (:func:`draw_effect`, :func:`write_phantom_data`) into ``folder``
    and run the stage on its files alone: the apex motion of every case fitted from the tracks
    (w from the side camera), the FE candidates swept at ``grid`` on ``mesh``, the analysis.
    Returns (hidden effect, its value, the analysis)."""
    effect, value = draw_effect(seed)
    folder = Path(folder)
    write_phantom_data(mesh, truth, folder, seed, effect, value, options)
    cameras = folder / "markers" / "cameras.yaml"
    rig = read_cameras(cameras)
    cases = {}
    for case in sorted(truth["apex_motion"]["cases"]):
        tracks = folder / "markers" / f"case_{case}.csv"
        motion = fit_apex_motion(read_marker_tracks(tracks, rig), rig, apex_marker=apex_marker, w_cameras=["side"])
        cases[case] = (tracks, ApexMotionTable.from_motion(motion))
    problem = build_problem(mesh, cases, cameras, PhantomSettings.from_params(stage_params, apex_marker=apex_marker), grid)
    return effect, value, analyse(problem, settings)


def check_hidden_case(seed: int, effect: str | None, value: float, analysis: Analysis) -> dict[str, Any]:
    """Issue 9's checks on one case, each failure a line in the row's ``failures``: the named cause
    is the hidden one and significant ("none", not significant, when nothing is hidden; a hidden
    material stiffening may come out "none": below the camera noise, module docstring); the
    recovered parameter lies within 3 standard errors + :data:`SURROGATE_TOLERANCE` of the truth;
    the held-out gain is positive."""
    named = analysis.cause or "none"
    row: dict[str, Any] = {"seed": seed, "hidden": effect or "none", "truth": value, "named": named, "significant": analysis.significant, "failures": []}
    row["heldout_gain_percent"] = {e["name"]: e.get("heldout_gain_percent") for e in analysis.ranking if e["name"] != "baseline"}
    if analysis.extended is not None:
        (parameter,) = analysis.extension_parameters()
        row.update(parameter=parameter["name"], units=parameter["units"], value=parameter["value"], se=parameter["standard_error"], gain=analysis.gain_percent, gain_ci95=list(analysis.gain_ci95))
    if effect == "material_stiffening" and analysis.cause is None:
        row["note"] = "undetected: below the camera noise under a kinematic drive (accepted)"
        return row
    if analysis.cause != effect or analysis.significant != (effect is not None):
        row["failures"].append(f"named {named} (significant {analysis.significant}), held-out gains {row['heldout_gain_percent']}")
    if effect is not None and analysis.cause == effect:
        if not abs(row["value"] - value) < 3 * row["se"] + SURROGATE_TOLERANCE * abs(value):
            row["failures"].append(f"{row['parameter']} = {row['value']:.5g} +- {row['se']:.2g}, truth {value:.5g}")
        if not analysis.gain_percent > 0:
            row["failures"].append(f"gain {analysis.gain_percent:.3g} %")
    return row
