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
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from cardiocal.discrepancy.phantom import FE_CANDIDATES, physics
from cardiocal.fe import Options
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
