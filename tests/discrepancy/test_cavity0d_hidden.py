"""Hidden effects of the 0D family written independently of the stage.

The generator (:mod:`cardiocal.synth.cavity_effects`) shares nothing with the stage's candidates:
these tests check that (its imports), that its truth is another ventricle, the physics of its own
effect forms, and then run cases through the oracle (tests/discrepancy/hidden_cavity0d.py) as a
user would: the files read back, calibrated from the config, analysed, the verdict checked
against the contract's right answer.
"""

from __future__ import annotations

import ast
import importlib.util
from pathlib import Path

import numpy as np
import pytest

from cardiocal.reduced.cavity0d import cavity_from_config
from cardiocal.synth import cavity_effects as effects
from cardiocal.synth.cavity_effects import (
    CANDIDATE_KINDS,
    DEVELOPMENT_SEEDS,
    EVALUATION_SEEDS,
    KINDS,
    OUT_OF_LIST_KINDS,
    delayed_atrial_pressure,
    draw_case,
)
from cardiocal.synth.cavity_truth import QuadraticWallDrag

spec = importlib.util.spec_from_file_location(
    "hidden_cavity0d", Path(__file__).with_name("hidden_cavity0d.py")
)
assert spec is not None and spec.loader is not None
hidden_cavity0d = importlib.util.module_from_spec(spec)
spec.loader.exec_module(hidden_cavity0d)


def test_generator_shares_nothing_with_the_stage():
    """The generator imports nothing of the stage, its candidates or the calibration."""
    tree = ast.parse(Path(effects.__file__).read_text())
    imported = {node.module for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)} | {
        a.name for node in ast.walk(tree) if isinstance(node, ast.Import) for a in node.names
    }
    forbidden = [
        name
        for name in imported
        if name and name.startswith(("cardiocal.discrepancy", "cardiocal.calibrate"))
    ]
    assert not forbidden, forbidden


def test_seeds_cycle_through_every_kind_and_evaluation_is_disjoint(config):
    assert [draw_case(seed, config).kind for seed in range(len(KINDS))] == list(KINDS)
    assert set(KINDS) == {"none", *CANDIDATE_KINDS, *OUT_OF_LIST_KINDS} and OUT_OF_LIST_KINDS
    assert not set(DEVELOPMENT_SEEDS) & set(EVALUATION_SEEDS)
    counts = {
        kind: sum(KINDS[seed % len(KINDS)] == kind for seed in EVALUATION_SEEDS) for kind in KINDS
    }
    assert set(counts.values()) == {8}, counts


def test_truth_is_another_ventricle(config):
    """Per seed the Windkessel, sigma0 and the atrial level differ from the config's (by more than
    2 % in at least 6 of 8 seeds each) and stay within the drawn factor; the ventricle of a seed
    does not depend on the kind of its effect."""
    _, _, windkessel, atrial = cavity_from_config(config["cavity0d"])
    moved = {"Rp": 0, "Cd": 0, "sigma0": 0, "atrial": 0}
    for seed in range(8):
        truth = draw_case(seed, config, "none").truth
        ratios = {
            "Rp": truth.windkessel.Rp_pa_s_m3 / windkessel.Rp_pa_s_m3,
            "Cd": truth.windkessel.Cd_m3_per_pa / windkessel.Cd_m3_per_pa,
            "sigma0": truth.law.crossbridge.sigma0_pa / config["cavity0d"]["sigma0_pa"],
            "atrial": max(truth.atrial.pressure_pa) / max(atrial.pressure_pa),
        }
        for name, ratio in ratios.items():
            assert 1 / effects.SPREAD <= ratio <= effects.SPREAD, (seed, name, ratio)
            moved[name] += abs(ratio - 1) > 0.02
        same = draw_case(seed, config, "late_atrial_kick").truth
        assert (
            same.windkessel == truth.windkessel
            and same.law.crossbridge.sigma0_pa == truth.law.crossbridge.sigma0_pa
            and same.law.passive.C0_pa == truth.law.passive.C0_pa
        )
    assert min(moved.values()) >= 6, moved


def test_effect_forms_are_their_own(config):
    """The wall drag is quadratic in the rate (odd, scaling by 4 for a doubled rate, unlike the
    model's linear viscosity); the late kick moves every inner knot of the atrial curve by its
    delay and keeps the pressures; the pericardium's free volume sits below the clean ventricle's
    end-diastolic volume, so the sac bites in late filling."""
    drag = QuadraticWallDrag(500.0)
    assert drag.stress_pa(2.0) == pytest.approx(4 * drag.stress_pa(1.0)) and drag.stress_pa(
        -1.0
    ) == -drag.stress_pa(1.0)
    _, _, _, atrial = cavity_from_config(config["cavity0d"])
    late = delayed_atrial_pressure(atrial, 0.05)
    assert (
        late.pressure_pa == atrial.pressure_pa
        and late.time_s[0] == 0.0
        and late.time_s[-1] == atrial.time_s[-1]
    )
    np.testing.assert_allclose(np.array(late.time_s[1:-1]) - np.array(atrial.time_s[1:-1]), 0.05)
    with pytest.raises(ValueError):
        delayed_atrial_pressure(atrial, 0.2)
    case = draw_case(1, config, "pericardium")
    edv = effects.clean_end_diastolic_volume_m3(
        draw_case(1, config, "none").truth, config["cavity0d"]
    )
    assert (
        effects.PERICARDIUM_FREE_FRACTION[0] * edv
        <= case.truth.pericardium.free_volume_m3
        <= effects.PERICARDIUM_FREE_FRACTION[1] * edv
    )


def _run(seed: int, config: dict, tmp_path: Path) -> dict:
    row, _ = hidden_cavity0d.run_case(seed, config, tmp_path)
    assert not row["failures"], row
    return row


def test_a_clean_ventricle_gets_no_discrepancy(config, tmp_path):
    """Development seed 0: no effect, the verdict none (the baseline's held-out misfit within the
    noise)."""
    row = _run(0, config, tmp_path)
    assert row["kind"] == "none" and row["verdict"] == "none"


def test_a_pericardium_is_found_as_the_restraint(config, tmp_path):
    """Development seed 1: an exponential sac the stage's quadratic candidate does not share, named
    as pericardial restraint (partial: the forms differ)."""
    row = _run(1, config, tmp_path)
    assert row["kind"] == "pericardium" and row["cause"] == "pericardial_restraint"


@pytest.mark.slow
@pytest.mark.parametrize(
    "seed",
    [
        2,
        3,
        4,
        5,
        6,
        pytest.param(
            7,
            marks=pytest.mark.xfail(
                strict=True,
                reason="a quadratic wall drag the linear viscosity explains less than half of: "
                "answered unexplained, no wrong cause (docs/discrepancy.md, 0D confusion table)",
            ),
        ),
        8,
        9,
    ],
)
def test_hidden_cases_follow_the_verdict_contract(config, tmp_path, seed):
    """Development seeds 2-9 (a wall drag, a mitral leak, a late atrial kick, then every kind again;
    seed 7's drag is the known miss, an expected failure): the contract
    of the oracle (a candidate's physics named or partial with that candidate, the out-of-list
    late kick unexplained or partial, a clean ventricle none)."""
    _run(seed, config, tmp_path)
