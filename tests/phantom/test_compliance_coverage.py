"""Does the stated interval of the base compliance cover its truth when the model is wrong?

Each coverage case (:func:`tests.phantom.hidden_phantom.run_coverage_case`) writes camera data from
a truth on the 6 mm tube whose base rests on a spring bed of compliance c in 1.5-6 mm (every fourth
seed: a fixed base, c = 0) and runs the stage, with ``base_compliance`` as its only candidate, on
the 8 mm tube scaled about its axis by up to +-4 %: the geometry error a segmentation makes. The
segmented study (``test_compliance_coverage_segmented_seed``) fits the stage's tube to the case's
own segmented image of the tube instead (tests/phantom/segmented_tube.py). Every case records its
row; benchmarks/discrepancy_coverage.py runs the seeds and tabulates the
coverage of the noise-only and the witness intervals.

The default suite checks the witness covariance's own statistics on a linear toy
(tests/discrepancy/test_witness_covariance.py); a case here costs about a minute of FE.
"""

from __future__ import annotations

import json

import pytest

from .hidden_phantom import (
    COVERAGE_SEEDS,
    SEGMENTED_COVERAGE_SEEDS,
    coverage_truth,
    run_coverage_case,
    stage_settings,
    with_model_error_terms,
)


@pytest.fixture(scope="session")
def four_marker_truth(tube_truth):
    return coverage_truth(tube_truth)


@pytest.mark.slow
@pytest.mark.parametrize("seed", COVERAGE_SEEDS)
def test_compliance_coverage_seed(
    seed,
    truth_meshes,
    tube_phantom,
    tube_phantom_refined,
    four_marker_truth,
    config,
    tmp_path,
    record_property,
):
    row = run_coverage_case(
        seed,
        truth_meshes,
        tube_phantom,
        four_marker_truth,
        tmp_path,
        with_model_error_terms(stage_settings(config)),
        tube_phantom_refined,
    )
    record_property("case", json.loads(json.dumps(row, default=lambda value: value.item())))
    assert "ci95_mm" in row, (
        row
    )  # the compliance was fitted (the coverage itself is the benchmark's)


@pytest.mark.slow
@pytest.mark.parametrize("seed", SEGMENTED_COVERAGE_SEEDS)
def test_compliance_coverage_segmented_seed(
    seed,
    truth_meshes,
    tube_phantom,
    tube_phantom_refined,
    four_marker_truth,
    config,
    tmp_path,
    record_property,
):
    """The same kind of case with the stage's tube fitted to the case's own segmentation of the
    tube's image (tests/phantom/segmented_tube.py): a geometry error the stage's radial geometry
    term did not write."""
    row = run_coverage_case(
        seed,
        truth_meshes,
        tube_phantom,
        four_marker_truth,
        tmp_path,
        with_model_error_terms(stage_settings(config)),
        tube_phantom_refined,
        segmented=True,
    )
    record_property("case", json.loads(json.dumps(row, default=lambda value: value.item())))
    assert "ci95_mm" in row, row
