"""Independent code: the tube under base-fixed extension + twist, this solver against CalculiX.

Slow (CalculiX takes about a minute on 2 cores); installs the Debian package calculix-ccx when
ccx is missing. CalculiX's C3D10 is a displacement-only quadratic tetrahedron with a bulk modulus
of 1000 mu, so it is stiffer than the mixed element at the clamped edges on a coarse mesh.
"""

import json
import shutil
import subprocess

import numpy as np
import pytest

from cardiocal.fe import NeoHookean, PrescribedDisplacement
from cardiocal.fe.solver import Problem
from cardiocal.mesh import primitives
from cardiocal.verification import RivlinExtensionTorsion
from cardiocal.verification.calculix import run_calculix
from cardiocal.verification.verify import VERIFICATIONS

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def ccx():
    if shutil.which("ccx") is None:
        subprocess.run(["apt-get", "update", "-qq"], check=True)
        subprocess.run(
            ["apt-get", "install", "-y", "-qq", "calculix-ccx"],
            check=True,
            env={"DEBIAN_FRONTEND": "noninteractive", "PATH": "/usr/sbin:/usr/bin:/sbin:/bin"},
        )
    return shutil.which("ccx")


def test_calculix_matches_rivlin_on_the_same_mesh(ccx):
    """The deck writer and parser are right: CalculiX reproduces Rivlin's force and torque."""
    exact = RivlinExtensionTorsion(
        10.0, 20.0, 50.0, 1.2, np.deg2rad(20.0) / 50.0, inner_radius_mm=10.0
    )
    mesh = primitives.thick_tube(10.0, 20.0, 50.0, 5.0)
    bcs = [
        PrescribedDisplacement(face, lambda X, t: exact.displacement(X, t))
        for face in ("bottom", "top")
    ]
    problem = Problem(mesh, NeoHookean(10.0), bcs)
    result = run_calculix(problem, 1.0, 10.0, "top", increments=10)
    x = (
        problem.space.nodes_mm[:, result.reaction_nodes].T
        + result.displacement_mm[result.reaction_nodes]
    )
    force = result.reaction_mn.sum(axis=0)
    moment = np.cross(x, result.reaction_mn).sum(axis=0)
    # K = 1000 mu: about 0.06 % compressibility error in the force
    assert force[2] == pytest.approx(exact.axial_force_mn, rel=2e-3)
    assert moment[2] == pytest.approx(exact.torque_mn_mm, rel=2e-3)


def test_calculix_verification(ccx, tmp_path):
    result = json.loads(VERIFICATIONS["calculix"](tmp_path).read_text())
    assert abs(result["torque_relative_difference"]) < 5e-3
    assert abs(result["axial_force_relative_difference"]) < 2e-2
    assert result["max_displacement_difference_relative"] < 5e-2


def _glued_tube(
    element_mm: float, bed_kpa_per_mm: float = 10.0, glue_kpa_per_mm: float = 200.0
) -> Problem:
    """The tube on a spring bed (10 kPa/mm) at its bottom, glued (200 kPa/mm) at its top to a plate
    that rises 6 mm and turns 10 degrees about the axis a unit of load: the phantom's springs."""
    from cardiocal.fe import Spring

    def plate(X, t):
        angle = np.deg2rad(10.0) * t
        c, s = np.cos(angle), np.sin(angle)
        return np.vstack(
            [(c - 1) * X[0] - s * X[1], s * X[0] + (c - 1) * X[1], np.full_like(X[0], 6.0 * t)]
        )

    mesh = primitives.thick_tube(10.0, 20.0, 40.0, element_mm)
    return Problem(
        mesh,
        NeoHookean(36.75),
        [Spring("bottom", bed_kpa_per_mm), Spring("top", glue_kpa_per_mm, anchor=plate)],
    )


def test_calculix_agrees_with_this_solver_on_a_spring_bed_and_a_glued_plate(ccx):
    """The same springs written twice (consistent face matrices here; lumped SPRING1 elements to
    ground and SPRING2 elements to driven anchor nodes in CalculiX) with two elements (mixed P2/P1,
    displacement-only C3D10 at K = 1000 mu): at material points through the wall the two codes
    agree to 1 % of the largest displacement (measured 0.37 % on the 5 mm tube, 0.62 % at 8 mm).
    The bed written twice as stiff moves the points by more than 2 %. The glue's slip |u - g| is
    traction / k, so the glue half as stiff doubles CalculiX's slip (the two codes' mean nodal
    slips differ by 13 %: the glue's boundary layer, mu / k = 0.18 mm, is far below 5 mm elements,
    and a lumped and a consistent spring resolve it differently)."""
    from cardiocal.fe.boundary import Spring
    from cardiocal.fe.post import interpolate_p2, locate
    from cardiocal.fe.solver import boundary_facets
    from cardiocal.verification.calculix import run_calculix_states

    points = np.array(
        [
            [15.0, 0.0, 5.0],
            [0.0, -13.0, 20.0],
            [-17.0, 3.0, 35.0],
            [11.0, 11.0, 38.0],
            [19.5, 0.0, 20.0],
        ]
    ).T

    def at_points(problem, displacement):
        return interpolate_p2(problem.space, displacement, locate(problem, points), gradient=False)[
            0
        ]

    def mean_slip_mm(problem, displacement):
        glue = next(bc for bc in problem.bcs if isinstance(bc, Spring) and bc.anchor is not None)
        nodes = problem.space.ubasis.get_dofs(
            boundary_facets(problem.space.mesh, glue.boundary)
        ).all()
        g = glue.anchor_displacement(problem.space.nodes_mm[:, nodes], 1.0).T
        return float(np.linalg.norm(displacement[-1, nodes] - g, axis=1).mean())

    problem = _glued_tube(5.0)
    solved = problem.solve([0.5, 1.0]).displacement_mm
    ours, scale = at_points(problem, solved), np.abs(at_points(problem, solved)).max()
    calculix = run_calculix_states(
        problem, [0.5, 1.0], 36.75, increments=4, threads=2
    ).displacement_mm
    assert np.abs(at_points(problem, calculix) - ours).max() < 0.01 * scale, (
        np.abs(at_points(problem, calculix) - ours).max() / scale
    )
    slip = mean_slip_mm(problem, calculix)

    stiffer_bed = _glued_tube(5.0, bed_kpa_per_mm=20.0)
    wrong = run_calculix_states(
        stiffer_bed, [0.5, 1.0], 36.75, increments=4, threads=2
    ).displacement_mm
    assert np.abs(at_points(stiffer_bed, wrong) - ours).max() > 0.02 * scale
    softer_glue = _glued_tube(5.0, glue_kpa_per_mm=100.0)
    wrong = run_calculix_states(
        softer_glue, [0.5, 1.0], 36.75, increments=4, threads=2
    ).displacement_mm
    assert mean_slip_mm(softer_glue, wrong) == pytest.approx(2.0 * slip, rel=0.1)
