"""The CalculiX deck of a problem with face springs (no ccx needed): the lumped spring weights and
the elements and anchors they become."""

import numpy as np
import pytest

from cardiocal.fe import NeoHookean, Options, Spring
from cardiocal.fe.solver import Problem
from cardiocal.mesh import primitives
from cardiocal.verification.calculix import spring_node_weights_mm2, write_states_deck


@pytest.fixture(scope="module")
def tube_problem():
    """A tube (inner 10, outer 20 mm) on a spring bed at its bottom, glued at its top to a plate
    that rises 1 mm a unit of load."""
    mesh = primitives.thick_tube(10.0, 20.0, 40.0, 8.0)
    rise = lambda X, t: np.vstack([np.zeros_like(X[0]), np.zeros_like(X[0]), np.full_like(X[0], t)])  # noqa: E731
    bcs = [Spring("bottom", 10.0), Spring("top", 200.0, anchor=rise)]
    return Problem(mesh, NeoHookean(36.75), bcs, Options(progress=False))


def test_lumped_spring_weights_are_positive_and_add_up_to_the_face_area(tube_problem):
    nodes, weights = spring_node_weights_mm2(tube_problem, tube_problem.bcs[0])
    assert np.all(weights > 0)
    corners = np.isin(nodes, tube_problem.space.mesh.t.ravel())
    assert corners.any() and (~corners).any()  # corners and midsides both carry a share
    # the curved P2 faces of the annulus: its area to the accuracy of the 8 mm discretisation
    assert weights.sum() == pytest.approx(np.pi * (20.0**2 - 10.0**2), rel=2e-3)


def test_the_deck_ties_each_glued_node_to_a_driven_anchor(tube_problem, tmp_path):
    write_states_deck(tmp_path / "job.inp", tube_problem, np.array([0.5, 1.0]), 36.75, 36750.0, 4)
    text = (tmp_path / "job.inp").read_text()
    bottom, _ = spring_node_weights_mm2(tube_problem, tube_problem.bcs[0])
    top, top_weights = spring_node_weights_mm2(tube_problem, tube_problem.bcs[1])
    assert text.count("TYPE=SPRING1") == 3 * bottom.size
    assert text.count("TYPE=SPRING2") == 3 * top.size
    assert text.count("*STEP") == 2
    # the second step drives every anchor's z by the plate's rise at load 1, x and y held
    second = text.split("*STEP")[2].split("*NODE PRINT")[0]
    z_values = [
        float(line.split(",")[3])
        for line in second.splitlines()
        if line.count(",") == 3 and line.split(",")[1].strip() == "3"
    ]
    assert len(z_values) == top.size and np.allclose(z_values, 1.0)
    # the glue's stiffness, 200 kPa/mm times each node's share of the face
    stiffnesses = [float(block.split("\n")[2]) for block in text.split("*SPRING, ELSET=S1")[1:]]
    assert np.allclose(sorted(stiffnesses), sorted(np.repeat(200.0 * top_weights, 3)))
