"""The truth run: markers placed under the surface, the elastic base lowers the markers' |w|."""

from __future__ import annotations

import copy

import numpy as np

from cardiocal.fe import Options
from cardiocal.synth.truth_run import run_truth_case, truth_marker_references


def test_markers_lie_just_under_the_outer_surface(tube_phantom, tube_truth):
    references = truth_marker_references(tube_phantom, tube_truth)
    for marker, seen in tube_truth["truth_run"]["markers"]["seen_mm"].items():
        x, y, z = references[marker]
        assert (y, z) == (seen["y"], seen["z"])
        # 0.5 mm deep, within the chord error h^2 / (8 R) = 0.4 mm of the straight facets the ray hits
        assert abs(np.hypot(x, y) - (20.0 - 0.5)) < 8.0**2 / (8 * 20.0)
        assert x > 0  # on the side facing the camera (+x)


def test_elastic_base_reduces_marker_extension(tube_phantom, tube_truth):
    fixed = copy.deepcopy(tube_truth)
    fixed["truth_run"]["base_stiffness_kpa_per_mm"] = None
    options = Options(progress=False)
    frames, spring = run_truth_case(tube_phantom, tube_truth, "A", options)
    _, rigid = run_truth_case(tube_phantom, fixed, "A", options)
    peak = int(np.argmin(rigid[3][:, 2]))  # marker 3, nearest the apex: its largest extension
    # markers between base and apex: with a compliant base the base itself moves down, so the
    # markers near the base move further (more extension) than with the fixed base
    reference = truth_marker_references(tube_phantom, tube_truth)
    for marker in (1, 2, 3):
        w_spring = spring[marker][peak, 2] - reference[marker][2]
        w_rigid = rigid[marker][peak, 2] - reference[marker][2]
        assert w_spring < w_rigid < 0, (marker, w_spring, w_rigid)
