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

from cardiocal.fe import NeoHookean, PrescribedDisplacement, RivlinExtensionTorsion
from cardiocal.fe.calculix import run_calculix
from cardiocal.fe.solver import Problem
from cardiocal.fe.verify import VERIFICATIONS
from cardiocal.mesh import primitives

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def ccx():
    if shutil.which("ccx") is None:
        subprocess.run(["apt-get", "update", "-qq"], check=True)
        subprocess.run(["apt-get", "install", "-y", "-qq", "calculix-ccx"], check=True, env={"DEBIAN_FRONTEND": "noninteractive", "PATH": "/usr/sbin:/usr/bin:/sbin:/bin"})
    return shutil.which("ccx")


def test_calculix_matches_rivlin_on_the_same_mesh(ccx):
    """The deck writer and parser are right: CalculiX reproduces Rivlin's force and torque."""
    exact = RivlinExtensionTorsion(10.0, 20.0, 50.0, 1.2, np.deg2rad(20.0) / 50.0, inner_radius_mm=10.0)
    mesh = primitives.thick_tube(10.0, 20.0, 50.0, 5.0)
    bcs = [PrescribedDisplacement(face, lambda X, t: exact.displacement(X, t)) for face in ("bottom", "top")]
    problem = Problem(mesh, NeoHookean(10.0), bcs)
    result = run_calculix(problem, 1.0, 10.0, "top", increments=10)
    x = problem.space.nodes_mm[:, result.reaction_nodes].T + result.displacement_mm[result.reaction_nodes]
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
