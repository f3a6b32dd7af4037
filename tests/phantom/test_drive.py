"""The phantom drive: eq. 1 on every apex-plane node (or a compliant bond to it), the fixed base,
markers sampled each step."""

from __future__ import annotations

import numpy as np
import pytest

from cardiocal.errors import ConvergenceError, InputError
from cardiocal.fe.materials import NeoHookean
from cardiocal.fe.solver import Options
from cardiocal.mesh.primitives import thick_tube
from cardiocal.motion import ApexMotionTable, marker_displacement
from cardiocal.phantom import BaseSupport, apex_drive, simulate_cycle
from cardiocal.phantom.drive import apex_rim_elements, apex_slip_mm


@pytest.fixture(scope="module")
def tube():
    mesh = thick_tube(10.0, 20.0, 40.0, 8.0)
    return mesh.with_boundaries({"base": mesh.boundaries["bottom"], "apex": mesh.boundaries["top"]})


def test_apex_nodes_follow_eq1_and_the_fixed_base_stays(tube):
    time_s = np.linspace(0, 1, 1001)
    w_mm, theta_rad = 6 * np.sin(np.pi * time_s) ** 2, 0.4 * np.sin(np.pi * time_s) ** 2
    motion = ApexMotionTable(
        time_s,
        w_mm,
        theta_rad,
        np.gradient(w_mm, time_s),
        np.gradient(theta_rad, time_s),
        (0.0, 0.0, 40.0),
        12.0,
    )
    markers = {
        5: np.array([0.0, 12.0, 40.0]),
        9: np.array([0.0, 15.0, 0.0]),
        1: np.array([0.0, 19.5, 20.0]),
    }  # embedded 0.5 mm under the outer surface
    run = simulate_cycle(
        tube, NeoHookean(36.75), motion, BaseSupport(), markers, 0.25, Options(progress=False)
    )
    half = int(np.argmin(np.abs(run.time_s - 0.5)))
    u, v = marker_displacement(0.4, 12.0)
    np.testing.assert_allclose(
        run.marker_displacement_mm[half, run.marker_ids.index(5)], [u, v, 6.0], atol=1e-9
    )
    np.testing.assert_allclose(
        run.marker_displacement_mm[:, run.marker_ids.index(9)], 0.0, atol=1e-12
    )
    # a mid-wall marker moves up and turns with the drive, by less than the apex
    mid = run.marker_displacement_mm[half, run.marker_ids.index(1)]
    assert 0 < mid[2] < 6.0 and mid[0] > 0


def _tube_motion():
    time_s = np.linspace(0, 1, 1001)
    w_mm, theta_rad = 6 * np.sin(np.pi * time_s) ** 2, 0.4 * np.sin(np.pi * time_s) ** 2
    return ApexMotionTable(
        time_s,
        w_mm,
        theta_rad,
        np.gradient(w_mm, time_s),
        np.gradient(theta_rad, time_s),
        (0.0, 0.0, 40.0),
        12.0,
    )


def test_compliant_apex_bond_tends_to_the_rigid_drive_as_one_over_k(tube):
    """The apex face bonded to the disk's eq. 1 motion by k (kPa/mm): its slip |u - g| and the
    mid-wall marker's difference from the rigid drive both shrink as 1/k (ten times k: a tenth)."""
    motion = _tube_motion()
    markers = {1: np.array([0.0, 19.5, 20.0])}
    options = Options(progress=False)
    rigid = simulate_cycle(tube, NeoHookean(36.75), motion, BaseSupport(), markers, 0.5, options)
    slips, differences = [], []
    for k in (2000.0, 20000.0):  # measured: slip 0.039, 0.0043 mm; marker 0.0074, 0.00076 mm
        run = simulate_cycle(
            tube,
            NeoHookean(36.75),
            motion,
            BaseSupport(),
            markers,
            0.5,
            options,
            apex_stiffness_kpa_per_mm=k,
        )
        slips.append(apex_slip_mm(run.solution, motion)[0])  # t = 0.5 s: w = 6 mm, theta = 0.4 rad
        differences.append(
            np.abs(run.marker_displacement_mm[1] - rigid.marker_displacement_mm[1]).max()
        )
    assert apex_slip_mm(rigid.solution, motion).max() < 1e-12
    assert 0 < slips[1] < 0.01
    assert slips[0] / slips[1] == pytest.approx(10.0, rel=0.15)
    assert differences[0] / differences[1] == pytest.approx(10.0, rel=0.15)


def test_apex_bond_stiffness_must_be_positive():
    with pytest.raises(InputError, match="apex_attachment_stiffness_kpa_per_mm"):
        apex_drive(_tube_motion(), stiffness_kpa_per_mm=0.0)


def test_apex_rim_elements_touch_the_edges_of_the_driven_face(tube):
    """The tube's driven face is the annulus z = 40 mm between r = 10 and 20 mm: its rim is the two
    circles, and an element is on it when one of its vertices is."""
    x, y, z = tube.p
    radius = np.hypot(x, y)
    on_rim = np.isclose(z, 40.0) & (
        np.isclose(radius, 10.0, atol=1e-6) | np.isclose(radius, 20.0, atol=1e-6)
    )
    flagged = apex_rim_elements(tube)
    np.testing.assert_array_equal(flagged, on_rim[tube.t].any(axis=0))
    assert 0 < flagged.sum() < tube.t.shape[1] / 2


def test_an_inversion_at_the_rigid_rim_names_the_compliant_bond(tube, monkeypatch):
    """A cycle stopped by an element inverted at the rim of the rigidly bonded face says what it is
    and how to get past it; one stopped elsewhere, or under a compliant bond, keeps its message."""
    from cardiocal.fe import Problem

    rim, inner = (
        np.flatnonzero(apex_rim_elements(tube))[0],
        np.flatnonzero(~apex_rim_elements(tube))[0],
    )

    def stop_at(element):
        def solve(self, *args, **kwargs):
            raise ConvergenceError(
                f"load step 3: J <= 0 in 1 element(s) from {element}", int(element)
            )

        return solve

    markers = {1: np.array([0.0, 19.5, 20.0])}
    for element, bond, hinted in ((rim, None, True), (inner, None, False), (rim, 200.0, False)):
        monkeypatch.setattr(Problem, "solve", stop_at(element))
        with pytest.raises(ConvergenceError) as error:
            simulate_cycle(
                tube,
                NeoHookean(36.75),
                _tube_motion(),
                BaseSupport(),
                markers,
                0.5,
                Options(progress=False),
                apex_stiffness_kpa_per_mm=bond,
            )
        assert str(error.value).startswith(f"load step 3: J <= 0 in 1 element(s) from {element}")
        assert ("rim of the rigidly bonded apex face" in str(error.value)) == hinted
        assert ("phantom_fe.apex_attachment_stiffness_kpa_per_mm" in str(error.value)) == hinted
