"""The stage mesh's own error (``discrepancy_phantom.mesh_error``): Richardson's estimate from the
baseline on a finer mesh must predict the error the stage's mesh really makes.

On the tube (fixed base, case A's drive), the 8 mm stage mesh's baseline is compared with the same
tube at 4 mm, the reference the estimate stands for. The estimate, from a 5.33 mm mesh (refinement
1.5, order 2), must point the way the real error does (cosine over the cycle above 0.9) and must
not understate it. It overstates it: at 5.33 mm the tube is already nearly converged against the
8 mm one (the 8-5.33 mm difference alone is 1.2 times the markers' error against a 3 mm run, 1.04
times the strains'), so order 2's factor 1.8 gives about twice the error. A rank-one term is
meant to err that way: its whitening removes the error's direction whatever its size once that
is well above the noise (cardiocal.discrepancy.residuals), so an overstatement costs the fit one
direction a series, not a wider interval in the others. The estimate must also be stored and read
back with the runs. What it does to the intervals is the coverage study's
(benchmarks/discrepancy_coverage.py, the phantom_strain families).
"""

from __future__ import annotations

import numpy as np
import pytest

from cardiocal.discrepancy.fe_runs_store import read_fe_runs, write_fe_runs
from cardiocal.discrepancy.phantom import CANDIDATES
from cardiocal.discrepancy.phantom_fe import (
    CaseModel,
    GeometryError,
    MeshError,
    locate_sectors,
    model_error_sentence,
    model_error_summary,
    richardson_error,
    run_sector_strains,
)
from cardiocal.fe import NeoHookean
from cardiocal.io import Meta
from cardiocal.phantom.drive import BaseSupport
from cardiocal.phantom.simulate import simulate_cycle
from cardiocal.synth.truth_run import truth_motion_table

from .test_discrepancy_fe import MU_KPA, OPTIONS, STEP_S, references
from .test_strain_witness import sector_points

REFINEMENT, ORDER = 1.5, 2.0


def test_richardson_error_is_exact_for_a_power_law():
    # q(h) = q* + C h^p: the estimate from h and h / r is q* - q(h) exactly
    exact, c, h, r, p = 2.0, 0.3, 8.0, 1.5, 2.0
    coarse, fine = exact + c * h**p, exact + c * (h / r) ** p
    assert richardson_error(np.array(coarse), np.array(fine), r, p) == pytest.approx(exact - coarse)
    with pytest.raises(ValueError, match="refinement ratio > 1"):
        MeshError(None, 1.0)


def cosine(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.ravel(a) @ np.ravel(b) / (np.linalg.norm(a) * np.linalg.norm(b)))


@pytest.fixture(scope="module")
def estimated(tube_phantom, tube_phantom_at, tube_truth):
    """(model with its baseline and estimated mesh error, the 4 mm reference run)."""
    motion = truth_motion_table(tube_truth, "A")
    model = CaseModel(
        tube_phantom,
        motion,
        references(),
        MU_KPA,
        STEP_S,
        OPTIONS,
        candidates=("base_compliance",),
        strain_points=sector_points(),
        mesh_error=MeshError(tube_phantom_at(8.0 / REFINEMENT), REFINEMENT, ORDER),
    )
    model.solve_baseline()
    reference = simulate_cycle(
        tube_phantom_at(4.0),
        NeoHookean(MU_KPA),
        motion,
        BaseSupport(),
        references(),
        STEP_S,
        OPTIONS,
    )
    return model, reference


def test_the_estimate_predicts_the_stage_meshs_error(estimated):
    model, reference = estimated
    traj = model.trajectories
    actual = reference.marker_displacement_mm - traj.baseline_mm
    estimate = traj.model_error_mm["mesh"]
    assert cosine(estimate, actual) > 0.9, cosine(estimate, actual)
    ratio = np.linalg.norm(estimate) / np.linalg.norm(actual)
    assert 1.0 < ratio < 3.0, ratio  # 2.15 (module docstring)
    strain_actual = (
        run_sector_strains(reference.solution, locate_sectors(reference.solution, sector_points()))[
            0
        ]
        - traj.baseline_strain
    )
    assert cosine(traj.strain_model_error["mesh"], strain_actual) > 0.9
    ratio = np.linalg.norm(traj.strain_model_error["mesh"]) / np.linalg.norm(strain_actual)
    assert 1.0 < ratio < 3.0, ratio


def test_the_estimate_is_stored_with_the_runs(estimated, tmp_path):
    model, _ = estimated
    candidates = {"base_compliance": CANDIDATES["base_compliance"]}
    write_fe_runs(tmp_path / "runs.h5", {"A": model.trajectories}, candidates, Meta())
    stored = read_fe_runs(tmp_path / "runs.h5")["A"]
    np.testing.assert_array_equal(
        stored.model_error_mm["mesh"], model.trajectories.model_error_mm["mesh"]
    )
    np.testing.assert_array_equal(
        stored.strain_model_error["mesh"], model.trajectories.strain_model_error["mesh"]
    )


def test_a_model_error_run_that_stops_leaves_the_case_to_its_witnesses(
    tube_phantom, tube_phantom_at, tube_truth, monkeypatch
):
    """The finer mesh's cycle stops (as the rigid apex bond's rim can stop it): the case keeps
    neither shape, and the JSON's summary and the sentence say why."""
    from cardiocal.discrepancy import phantom_fe
    from cardiocal.errors import ConvergenceError

    finer = tube_phantom_at(8.0 / REFINEMENT)
    solve = phantom_fe.simulate_cycle

    def stopping(mesh, *args, **kwargs):
        if mesh is finer:
            raise ConvergenceError("load step 6 (load 0.35): J <= 0 in 1 element(s)", 7)
        return solve(mesh, *args, **kwargs)

    monkeypatch.setattr(phantom_fe, "simulate_cycle", stopping)
    model = CaseModel(
        tube_phantom,
        truth_motion_table(tube_truth, "A"),
        references(),
        MU_KPA,
        STEP_S,
        OPTIONS,
        candidates=("base_compliance",),
        mesh_error=MeshError(finer, REFINEMENT, ORDER),
        geometry_error=GeometryError(tube_phantom.scaled((1.05, 1.05, 1.0)), references()),
    )
    traj = model.solve_baseline()
    assert traj.model_error_mm == {} and traj.strain_model_error == {}
    assert model.model_error_stopped.startswith("the baseline on the finer mesh: load step 6")
    summary = model_error_summary({"A": model})
    assert summary["not_estimated"] == {"A": model.model_error_stopped}
    assert "could not be estimated in case(s) A" in model_error_sentence(summary)
