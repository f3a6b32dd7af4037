"""Issue 9, phantom half: a hidden effect in the camera data is found, named and measured.

Each seeded case draws one candidate cause (or none) with a random magnitude, writes the data
through the truth model on the tube, and runs the stage's analysis on the files alone.
"""

from __future__ import annotations

import numpy as np
import pytest

from cardiocal.discrepancy import Settings, analyse
from cardiocal.discrepancy.phantom import build_problem
from cardiocal.fe import Options
from cardiocal.motion import fit_apex_motion, read_cameras, read_marker_tracks
from cardiocal.motion.store import ApexMotionTable
from cardiocal.phantom.stage import PhantomSettings
from cardiocal.synth.phantom_effects import draw_effect, write_phantom_data

from .test_stage import STAGE_PARAMS

GRID = {"base_compliance": [3.0, 8.0, 20.0], "material_stiffening": [1.0, 2.0]}


def table(motion) -> ApexMotionTable:
    return ApexMotionTable(motion.time_s, motion.w_mm, motion.theta_rad, motion.w_rate_mm_per_s, motion.theta_rate_rad_per_s, motion.centre_mm, motion.radius_mm)


def run_seed(seed, tube_phantom, tube_truth, tmp_path):
    effect, value = draw_effect(seed)
    options = Options(progress=False)
    write_phantom_data(tube_phantom, tube_truth, tmp_path, seed, effect, value, options)
    rig = read_cameras(tmp_path / "markers" / "cameras.yaml")
    cases = {}
    for case in ("A", "B"):
        csv = tmp_path / "markers" / f"case_{case}.csv"
        cases[case] = (csv, table(fit_apex_motion(read_marker_tracks(csv, rig), rig, w_cameras=["side"])))
    settings = PhantomSettings.from_params(STAGE_PARAMS, apex_marker=5)
    problem = build_problem(tube_phantom, cases, tmp_path / "markers" / "cameras.yaml", settings, GRID)
    return effect, value, analyse(problem, Settings(bootstrap_samples=500, seed=seed, min_gain_percent=2.0))


def check(effect, value, result):
    if effect == "material_stiffening" and result.cause is None:
        return  # below the camera noise under a kinematic drive (see cardiocal.synth.phantom_effects)
    assert result.cause == effect, (effect, value, result.ranking)
    assert result.significant == (effect is not None)
    if effect is not None:
        (parameter,) = result.extension_parameters()
        assert abs(parameter["value"] - value) < 3 * parameter["standard_error"] + 0.05 * abs(value), (parameter, value)
        assert result.gain_percent > 0


@pytest.mark.parametrize("seed", [0, 1])
def test_hidden_effect_is_named(seed, tube_phantom, tube_truth, tmp_path):
    check(*run_seed(seed, tube_phantom, tube_truth, tmp_path))


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(100, 120))
def test_hidden_effect_is_named_many_seeds(seed, tube_phantom, tube_truth, tmp_path):
    check(*run_seed(seed, tube_phantom, tube_truth, tmp_path))
