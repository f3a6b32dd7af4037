"""Rivlin's exact extension-torsion solution: closed form, FE verification, convergence rate."""

import json

import numpy as np
import pytest

from cardiocal.verification import RivlinExtensionTorsion
from cardiocal.verification.verify import VERIFICATIONS


def test_tube_solution_reduces_to_the_solid_cylinder():
    """A vanishing hole gives the solid cylinder's closed-form force and torque."""
    solid = RivlinExtensionTorsion(10.0, 10.0, 30.0, 1.25, 0.02)
    tube = RivlinExtensionTorsion(10.0, 10.0, 30.0, 1.25, 0.02, inner_radius_mm=1e-3)
    assert tube.axial_force_mn == pytest.approx(solid.axial_force_mn, rel=1e-6)
    assert tube.torque_mn_mm == pytest.approx(solid.torque_mn_mm, rel=1e-6)


def test_tube_surfaces_are_traction_free_and_volume_preserved():
    tube = RivlinExtensionTorsion(10.0, 20.0, 50.0, 1.2, np.deg2rad(20) / 50, inner_radius_mm=10.0)
    assert tube.radial_stress_kpa(10.0) == 0.0
    assert abs(tube.radial_stress_kpa(20.0)) < 1e-10
    a_i, a_o = tube.deformed_inner_radius_mm, float(tube.radius(20.0))
    assert tube.stretch * (a_o**2 - a_i**2) == pytest.approx(20.0**2 - 10.0**2, rel=1e-12)
    # torsion pulls the inner surface outwards relative to pure extension (Poynting-type effect)
    assert a_i != pytest.approx(10.0 / np.sqrt(1.2), rel=1e-6)


def test_rivlin_verification(tmp_path):
    path = VERIFICATIONS["rivlin"](tmp_path)
    assert path == tmp_path / "rivlin.json"
    result = json.loads(path.read_text())
    for key in (
        "mu_kpa",
        "radius_mm",
        "length_mm",
        "stretch",
        "twist_rad_per_mm_reference",
        "axial_force_n",
        "torque_n_mm",
        "dofs",
    ):
        assert key in result
    exact = RivlinExtensionTorsion(
        result["mu_kpa"],
        result["radius_mm"],
        result["length_mm"],
        result["stretch"],
        result["twist_rad_per_mm_reference"],
    )
    assert result["axial_force_n"] == pytest.approx(exact.axial_force_mn * 1e-3, rel=5e-5)
    assert result["torque_n_mm"] == pytest.approx(exact.torque_mn_mm * 1e-3, rel=5e-5)
    study = result["study"]
    errors = [row["displacement_l2_relative_error"] for row in study]
    assert errors[-1] < 5e-5
    # P2 displacements: L2 error O(h^3)
    assert min(result["displacement_l2_rates"]) > 2.7
    force_errors = [abs(row["axial_force_relative_error"]) for row in study]
    assert force_errors == sorted(force_errors, reverse=True)
    assert "meta" in result


@pytest.mark.slow
def test_tube_mesh_convergence(tmp_path):
    """The benchmark tube: force and torque within 0.01 % of exact at h = 3 mm, errors falling with
    h."""
    result = json.loads(VERIFICATIONS["rivlin_tube"](tmp_path).read_text())
    coarse, fine = result["study"]
    assert (
        abs(fine["axial_force_relative_error"]) < 1e-4 and abs(fine["torque_relative_error"]) < 1e-4
    )
    assert fine["displacement_l2_relative_error"] < coarse["displacement_l2_relative_error"] / 3
