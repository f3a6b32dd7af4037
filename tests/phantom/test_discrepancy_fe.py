"""The phantom family on the FE model itself: runs with exact slopes, refined at the estimates.

On the 8 mm tube (conftest.py) driven by the tube truth's apex motion of case A, the
markers of an elastic base of compliance c = mu / k = 4 mm are "measured" (the FE at 4 mm, at the
cameras' 200 frames/s, 0.05 mm of noise, an unknown rest position per series) in two cases (two
noise draws). The stage's model is the same FE, so the estimate must be right to its standard
error (identifiability, not discovery: the hidden-effect cases test that). Gauss-Newton on the FE
model must end within ``tolerance_se`` (1) of its standard errors of a run, within a few runs
(measured: runs at 0, 2.03, 3.76 and 3.998 mm, estimate 4.0008 +- 0.018 mm, the same to 1e-6 mm
as with one more run there), and agree with a sweep's PCHIP surrogate through 0, 3 and 10 mm where
that is accurate (3.9987 mm). The cases' runs go in two worker processes. The stored runs and
slopes (``results/discrepancy/phantom_fe_runs.h5``) give back the fitted model.
"""

from __future__ import annotations

import numpy as np
import pytest

from cardiocal.discrepancy import Settings
from cardiocal.discrepancy.fe_runs_store import read_fe_runs, write_fe_runs
from cardiocal.discrepancy.phantom import CANDIDATES, PhantomProblem, physics, sweep_case
from cardiocal.discrepancy.phantom_fe import CaseModel, RefineSettings, analyse_on_fe
from cardiocal.discrepancy.selection import analyse
from cardiocal.errors import InputError
from cardiocal.fe import Options
from cardiocal.io import Meta
from cardiocal.phantom.markers import MeasuredComponent, model_at_frames
from cardiocal.phantom.simulate import simulate_cycle
from cardiocal.synth.truth_run import truth_motion_table

TRUE_COMPLIANCE_MM = 4.0
MU_KPA = 36.75
STEP_S = 0.1
NOISE_MM = 0.05
#: markers on the tube's outer surface (0.5 mm deep), as the top camera sees them (y, z)
MARKERS = {1: (4.0, -8.0), 2: (-4.0, -18.0), 3: (3.0, -28.0)}
OPTIONS = Options(relative_tolerance=1e-9, absolute_tolerance=1e-11, progress=False)


def references() -> dict[int, np.ndarray]:
    return {m: np.array([np.sqrt(20.0**2 - y**2) - 0.5, y, z]) for m, (y, z) in MARKERS.items()}


@pytest.fixture(scope="module")
def tube_case(tube_phantom, tube_truth):
    """(motion, the measured components of two noise draws of the FE at the true compliance)."""
    motion = truth_motion_table(tube_truth, "A")
    material, base = physics("base_compliance", TRUE_COMPLIANCE_MM, MU_KPA)
    truth = simulate_cycle(tube_phantom, material, motion, base, references(), STEP_S, OPTIONS)
    frames = np.arange(motion.time_s[0], motion.time_s[-1] + 1e-9, 1.0 / 200.0)
    measured = {}
    for case, seed in (("A", 1), ("B", 2)):
        rng = np.random.default_rng(seed)
        measured[case] = [
            MeasuredComponent(
                m,
                component,
                frames,
                rng.normal(0.0, 20.0)
                + model_at_frames(truth.time_s, truth.marker_displacement_mm[:, row, axis], frames)
                + rng.normal(0.0, NOISE_MM, frames.size),
            )
            for row, m in enumerate(truth.marker_ids)
            for component, axis in (("v", 1), ("w", 2))
        ]
    return motion, measured


def test_gauss_newton_on_the_fe_model_recovers_the_compliance_on_a_run(
    tube_phantom, tube_case, tmp_path
):
    motion, measured = tube_case
    candidates = {name: CANDIDATES[name] for name in ("base_compliance", "material_stiffening")}
    settings = Settings(bootstrap_samples=200, seed=1, min_gain_percent=2.0)
    models = {
        case: CaseModel(tube_phantom, motion, references(), MU_KPA, STEP_S, OPTIONS)
        for case in measured
    }
    analysis, problem = analyse_on_fe(
        models,
        measured,
        candidates,
        settings,
        RefineSettings(tolerance_se=1.0, max_runs=8),
        workers=2,
    )
    assert analysis.cause == "base_compliance", analysis.ranking
    (parameter,) = analysis.extension_parameters()
    value, se = parameter["value"], parameter["standard_error"]
    assert abs(value - TRUE_COMPLIANCE_MM) < 3 * se, parameter
    runs = problem.trajectories["A"].values["base_compliance"]
    assert np.min(np.abs(runs - value)) <= 1.0 * se, runs  # ended within a standard error of a run
    assert 2 <= runs.size <= 5, (
        runs
    )  # the baseline and at most four accepted iterates (of the eight allowed)

    # the stored FE model (runs and exact slopes) is the fitted one: at the estimate, between runs
    write_fe_runs(tmp_path / "runs.h5", problem.trajectories, candidates, Meta())
    stored = read_fe_runs(tmp_path / "runs.h5")
    for case, model in problem.trajectories.items():
        for name, at in (
            ("base_compliance", value),
            ("base_compliance", 0.5 * runs[1]),
            ("material_stiffening", 0.3),
            (None, 0.0),
        ):
            np.testing.assert_array_equal(stored[case].at(name, at), model.at(name, at))

    swept = {
        case: sweep_case(
            tube_phantom,
            motion,
            references(),
            {"base_compliance": [3.0, 10.0], "material_stiffening": [1.0]},
            MU_KPA,
            STEP_S,
            OPTIONS,
        )
        for case in measured
    }
    on_sweep = analyse(PhantomProblem(swept, measured, candidates), settings)
    (surrogate,) = [
        p for e in on_sweep.ranking if e["name"] == "base_compliance" for p in e["parameters"]
    ]
    # where a sweep's PCHIP surrogate is accurate (0, 3, 10 mm: 0.1 standard errors here) both agree
    assert abs(surrogate["value"] - value) < 0.5 * se, (surrogate, parameter)


@pytest.mark.parametrize(
    "section",
    [
        {"tolerance_se": 0.0, "max_runs": 4},
        {"tolerance_se": float("nan"), "max_runs": 4},
        {"tolerance_se": 0.2, "max_runs": 0},
    ],
)
def test_bad_refinement_settings_name_the_config_key(section):
    with pytest.raises(InputError, match=r"^config/config.yaml: discrepancy_phantom.fe_runs: "):
        RefineSettings.from_config(section, "config/config.yaml")


def test_the_case_model_runs_and_slopes_keep_the_configured_apex_bond(tube_phantom, tube_truth):
    """A compliant apex bond configured for the simulation (``phantom_fe``) is the bond of every
    run of the discrepancy stage and of their slopes: the baseline is the simulation's own cycle
    (not the rigid bond's, 0.1 mm and more away here), and a run's exact slope in c is the central
    difference of runs at c +- h with that bond (the rigid bond's sensitivity would differ)."""
    from cardiocal.discrepancy.phantom import simulate_variant

    motion = truth_motion_table(tube_truth, "A")
    bond_kpa_per_mm = 5.0
    model = CaseModel(
        tube_phantom,
        motion,
        references(),
        MU_KPA,
        STEP_S,
        OPTIONS,
        candidates=("base_compliance",),
        apex_stiffness_kpa_per_mm=bond_kpa_per_mm,
    )
    baseline = model.solve_baseline().at(None, 0.0)
    assert model.folds["folded_steps"] == 0 and 0.0 < model.folds["min_node_jacobian"] < 1.0, (
        model.folds
    )  # the 8 mm tube does not fold
    assert (
        model.folds["nearest_marker"] in references()
        and model.folds["steps"] == baseline.shape[0] - 1
    )
    bonded = simulate_variant(
        tube_phantom, motion, references(), None, 0.0, MU_KPA, STEP_S, OPTIONS, bond_kpa_per_mm
    )
    rigid = simulate_variant(tube_phantom, motion, references(), None, 0.0, MU_KPA, STEP_S, OPTIONS)
    np.testing.assert_allclose(baseline, bonded.marker_displacement_mm, rtol=0, atol=1e-9)
    assert np.abs(bonded.marker_displacement_mm - rigid.marker_displacement_mm).max() > 0.1

    value, h = 2.0, 0.05
    slope = model.add_run("base_compliance", value).slope_mm["base_compliance"][1]
    plus, minus = (
        simulate_variant(
            tube_phantom,
            motion,
            references(),
            "base_compliance",
            c,
            MU_KPA,
            STEP_S,
            OPTIONS,
            bond_kpa_per_mm,
        ).marker_displacement_mm
        for c in (value + h, value - h)
    )
    difference = (plus - minus) / (2 * h)
    assert np.abs(slope - difference).max() < 1e-3 * np.abs(difference).max(), np.abs(
        slope - difference
    ).max()


def test_a_folded_baseline_is_stated_after_the_verdict():
    """No fold, no words; a fold names the case of the smallest J, the nearest marker, the steps,
    and the apex rim where the fold is there."""
    from cardiocal.discrepancy.phantom import folds_sentence

    clean = {
        "min_node_jacobian": 0.3,
        "time_s": 0.4,
        "element_centroid_mm": [0, 0, -60],
        "folded_steps": 0,
        "steps": 20,
        "nearest_marker": 4,
        "nearest_marker_distance_mm": 9.0,
    }
    assert folds_sentence({"A": clean, "B": None}) == "" and folds_sentence(None) == ""
    folded = {
        **clean,
        "min_node_jacobian": -1.05,
        "folded_steps": 7,
        "nearest_marker_distance_mm": 17.4,
    }
    assert folds_sentence({"A": {**folded, "min_node_jacobian": -0.5}, "B": folded}) == (
        " The baseline's own cycle folds an element 17 mm from marker 4 (J = -1.05 at a node at t "
        "= 0.40 s in case B, in 7 of its 20 steps): the misfit near it is partly the model's "
        "numerics."
    )
    assert folds_sentence({"A": {**folded, "on_apex_rim": True}}).startswith(
        " The baseline's own cycle folds an element at the apex rim, 17 mm from marker 4 ("
    )
