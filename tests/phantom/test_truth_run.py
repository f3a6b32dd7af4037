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
        # 0.5 mm deep, within the chord error h^2 / (8 R) = 0.4 mm of the straight facets the ray
        # hits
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


def test_truth_apex_bond_slips_only_when_compliant(tube_phantom, tube_truth):
    """``truth_run.apex_stiffness_kpa_per_mm`` reaches the truth run: a glued apex face slips off
    the disk's eq. 1 motion by about traction / k, a rigid one (key absent) follows it exactly."""
    from cardiocal.phantom.drive import apex_slip_mm
    from cardiocal.synth.truth_run import simulate_truth, truth_motion_table

    glued = copy.deepcopy(tube_truth)
    glued["truth_run"]["apex_stiffness_kpa_per_mm"] = 200.0
    motion = truth_motion_table(tube_truth, "A")
    options = Options(progress=False)
    rigid_slip = apex_slip_mm(
        simulate_truth(tube_phantom, tube_truth, "A", options=options).solution, motion
    )
    glued_slip = apex_slip_mm(
        simulate_truth(tube_phantom, glued, "A", options=options).solution, motion
    )
    assert rigid_slip.max() < 1e-9
    # the disk pulls the 40 mm tube by up to 8 mm: a nominal stress of order E * 8 / 40 ~ 20 kPa
    # (E = 3 mu), so a slip of order 20 / 200 = 0.1 mm (0.18 measured), within a factor of 5
    assert 0.02 < glued_slip.max() < 0.5
