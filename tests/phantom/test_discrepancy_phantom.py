"""Issue 9, phantom half: a hidden effect in the camera data is found, named and measured.

Each seeded case draws one candidate cause (or none) with a random magnitude, writes the data
through the truth model on the tube, and runs the stage's analysis on the files alone
(:func:`cardiocal.synth.phantom_effects.run_hidden_case`; checks: ``check_hidden_case``). Each case
records its row (``record_property("case", row)``): benchmarks/discrepancy_phantom_confusion.py
runs the slow cases through pytest and tabulates the rows (confusion matrix, per-seed table).
"""

from __future__ import annotations

import time

import pytest

from cardiocal.discrepancy import Settings
from cardiocal.synth.phantom_effects import check_hidden_case, run_hidden_case

from .test_stage import STAGE_PARAMS

GRID = {"base_compliance": [3.0, 8.0, 20.0], "material_stiffening": [1.0, 2.0]}


def run_seed(seed, tube_phantom, tube_truth, tmp_path, record_property):
    start = time.perf_counter()
    settings = Settings(bootstrap_samples=500, seed=seed, min_gain_percent=2.0)
    row = check_hidden_case(seed, *run_hidden_case(tube_phantom, tube_truth, tmp_path, seed, STAGE_PARAMS, 5, GRID, settings))
    row["wall_s"] = time.perf_counter() - start
    record_property("case", row)
    assert not row["failures"], row


@pytest.mark.parametrize("seed", [0, 1])
def test_hidden_effect_is_named(seed, tube_phantom, tube_truth, tmp_path, record_property):
    run_seed(seed, tube_phantom, tube_truth, tmp_path, record_property)


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(100, 120))
def test_hidden_effect_is_named_many_seeds(seed, tube_phantom, tube_truth, tmp_path, record_property):
    run_seed(seed, tube_phantom, tube_truth, tmp_path, record_property)
