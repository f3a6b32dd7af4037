"""The phantom drive: eq. 1 on every apex-plane node, the fixed base, markers sampled each step."""

from __future__ import annotations

import numpy as np
import pytest
from cardiocal.fe.materials import NeoHookean
from cardiocal.fe.solver import Options
from cardiocal.mesh.primitives import thick_tube
from cardiocal.motion import ApexMotionTable, marker_displacement
from cardiocal.phantom import BaseSupport, simulate_cycle


@pytest.fixture(scope="module")
def tube():
    mesh = thick_tube(10.0, 20.0, 40.0, 8.0)
    return mesh.with_boundaries({"base": mesh.boundaries["bottom"], "apex": mesh.boundaries["top"]})


def test_apex_nodes_follow_eq1_and_the_fixed_base_stays(tube):
    time_s = np.linspace(0, 1, 1001)
    w_mm, theta_rad = 6 * np.sin(np.pi * time_s) ** 2, 0.4 * np.sin(np.pi * time_s) ** 2
    motion = ApexMotionTable(time_s, w_mm, theta_rad, np.gradient(w_mm, time_s), np.gradient(theta_rad, time_s), (0.0, 0.0, 40.0), 12.0)
    markers = {5: np.array([0.0, 12.0, 40.0]), 9: np.array([0.0, 15.0, 0.0]), 1: np.array([0.0, 19.5, 20.0])}  # embedded 0.5 mm under the outer surface
    run = simulate_cycle(tube, NeoHookean(36.75), motion, BaseSupport(), markers, 0.25, Options(progress=False))
    half = int(np.argmin(np.abs(run.time_s - 0.5)))
    u, v = marker_displacement(0.4, 12.0)
    np.testing.assert_allclose(run.marker_displacement_mm[half, run.marker_ids.index(5)], [u, v, 6.0], atol=1e-9)
    np.testing.assert_allclose(run.marker_displacement_mm[:, run.marker_ids.index(9)], 0.0, atol=1e-12)
    # a mid-wall marker moves up and turns with the drive, by less than the apex
    mid = run.marker_displacement_mm[half, run.marker_ids.index(1)]
    assert 0 < mid[2] < 6.0 and mid[0] > 0
