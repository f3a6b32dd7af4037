"""Land et al. 2015 cardiac-mechanics benchmark: the ventricle mesh, the three problems on coarse
meshes (sign and symmetry of the deformation, distance from the published reference), and (slow) the
refinement study of ``cardiocal verify land2015``.

Reference values: the Simula-FEniCS entry of the benchmark (S. Pezzuto), finest level of
``summary_results.txt`` in github.com/finsberg/mechbench (problem 1 P2 ndiv 16: endpoint z
4.1690 mm; problem 2 axisymmetric P2 ndiv 64: apex z -26.612 / -28.279 mm, volume 10734.34 mm^3;
problem 3: -12.347 / -15.452 mm, 1795.89 mm^3), :data:`cardiocal.verification.land2015.REFERENCE`.
"""

import json

import numpy as np
import pytest
from scipy.spatial import cKDTree

from cardiocal.fe.assembly import MixedSpace
from cardiocal.verification import land2015

REF = land2015.REFERENCE


def _truncated_volume(rs, rl, base_z=5.0):
    """Volume of {r^2/rs^2 + z^2/rl^2 <= 1, z <= base_z} (closed form)."""
    return np.pi * rs**2 * ((base_z + rl) - (base_z**3 + rl**3) / (3 * rl**2))


def _quarter_turn(points):
    """Rotation by 90 degrees about the z axis of points (3, n)."""
    return np.stack([-points[1], points[0], points[2]])


def _quarter_turn_mismatch(solution):
    """max |u(R X) - R u(X)| relative to max |u| over the P2 nodes whose quarter-turned image is a
    node, and their count. The mesh is only partly symmetric (cardiac-geometries-core revolves one
    quarter; gmsh meshes the volumes apart), so the discrete solution is symmetric to the
    discretisation error."""
    X = solution.space.nodes_mm
    u = solution.displacement_mm[-1].T
    distance, image = cKDTree(X.T).query(_quarter_turn(X).T)
    paired = distance < 1e-9
    return np.abs(u[:, image[paired]] - _quarter_turn(u[:, paired])).max() / np.abs(u).max(), int(
        paired.sum()
    )


#: the coarsest ventricle mesh the default tests use (8,891-10,264 dofs; at ndiv 0.7 skfem's facet
#: mapping of the curved endocardium fails to invert, at 0.6 curving the edges inverts elements)
COARSE = 0.8


@pytest.fixture(scope="module")
def ventricle():
    return land2015.ellipsoid_mesh(1.0)


def test_ventricle_mesh_has_the_benchmark_shape(ventricle):
    """Curved P2 mesh: solid and cavity volumes of the truncated ellipsoid, tagged faces, apex
    vertices."""
    space = MixedSpace(ventricle, intorder=2)
    solid = _truncated_volume(10.0, 20.0) - _truncated_volume(7.0, 17.0)
    assert space.dx.sum() == pytest.approx(solid, rel=2e-5)
    assert set(ventricle.boundaries) == {"base", "endocardium", "epicardium"}
    base = ventricle.p[:, ventricle.facets[:, ventricle.boundaries["base"]]]
    np.testing.assert_allclose(base[2], 5.0, atol=1e-9)
    apex = land2015.apex_nodes(ventricle)
    np.testing.assert_allclose(ventricle.p[:, apex["endo"]], [0, 0, -17], atol=1e-9)
    np.testing.assert_allclose(ventricle.p[:, apex["epi"]], [0, 0, -20], atol=1e-9)
    # edge nodes of the endocardium lie on the ellipsoid
    dofs = space.ubasis.get_dofs(ventricle.boundaries["endocardium"]).all()
    x, y, z = space.nodes_mm[:, dofs]
    np.testing.assert_allclose((x**2 + y**2) / 49.0 + z**2 / 289.0, 1.0, atol=1e-9)


@pytest.fixture(scope="module")
def beam_run():
    return land2015.run(1, 1.0, steps=3)


def test_problem1_beam_bends_up_and_matches_the_reference(beam_run):
    """Pressure on the bottom face lifts the free end by ~3.2 mm and pulls it back in x; y stays on
    the mid-plane. The coarsest mesh (h = 1 mm, 1,464 dofs) is within 0.03 mm of the reference."""
    x, y, z = beam_run.values["p1_endpoint_mm"]
    assert z > 4.0 and x < 9.5
    assert (
        abs(y - 0.5) < 5e-3
    )  # the unstructured mesh is only approximately symmetric about y = 0.5
    assert z == pytest.approx(REF["p1_endpoint_mm"][2], abs=0.03)
    assert x == pytest.approx(REF["p1_endpoint_mm"][0], abs=0.02)


# The ventricle problems at 30 % of their loads in one step on the coarsest mesh (sign and symmetry;
# the full loads and the reference values are in the slow refinement study below).


@pytest.fixture(scope="module")
def inflation():
    return land2015.run(2, COARSE, steps=1, final_load=0.3)


def test_problem2_inflation_lengthens_and_inflates_symmetrically(inflation):
    """3 kPa: the apex moves down (both surfaces), the cavity grows, u(R X) = R u(X) for quarter
    turns R."""
    from cardiocal.fe.post import cavity_volume

    volume_0 = _truncated_volume(7.0, 17.0)
    assert cavity_volume(inflation.solution, "endocardium", step=None) == pytest.approx(
        volume_0, rel=2e-4
    )  # P2 geometry, ndiv 0.8
    v = inflation.values
    assert v["p2_apex_endo_z_mm"] < -17.0 - 2.0 and v["p2_apex_epi_z_mm"] < -20.0 - 2.0
    assert v["p2_apex_endo_z_mm"] - (-17.0) < v["p2_apex_epi_z_mm"] - (
        -20.0
    )  # the wall thins at the apex
    assert v["p2_cavity_volume_mm3"] > 1.5 * volume_0
    mismatch, pairs = _quarter_turn_mismatch(inflation.solution)
    assert pairs > 300 and mismatch < 0.02, (pairs, mismatch)
    apex = land2015.apex_nodes(inflation.solution.space.mesh)
    u_apex = inflation.solution.displacement_mm[-1][apex["endo"]]
    assert np.abs(u_apex[:2]).max() < 0.02 * abs(u_apex[2])


@pytest.fixture(scope="module")
def contraction():
    from dataclasses import replace

    return land2015.run(
        3, COARSE, replace(land2015.OPTIONS, quadrature_order=2), steps=1, final_load=0.3
    )


def test_problem3_contraction_shortens_empties_and_twists_symmetrically(contraction):
    """18 kPa active tension against 4.5 kPa: the apex rises, the cavity empties, the wall twists
    (4-point quadrature here; the study uses 11, see land2015.QUADRATURE)."""
    v = contraction.values
    assert v["p3_apex_endo_z_mm"] > -17.0 and v["p3_apex_epi_z_mm"] > -20.0, v
    assert v["p3_cavity_volume_mm3"] < 0.97 * _truncated_volume(7.0, 17.0), v
    mismatch, pairs = _quarter_turn_mismatch(contraction.solution)
    assert pairs > 300 and mismatch < 0.1, (pairs, mismatch)
    # the helix fibres turn the wall about the axis (the base is held): circumferential displacement
    space = contraction.solution.space
    X = space.nodes_mm
    u = contraction.solution.displacement_mm[-1].T
    mid = np.abs(X[2] + 5.0) < 2.0
    circumferential = (-X[1] * u[0] + X[0] * u[1]) / np.maximum(np.hypot(X[0], X[1]), 1e-9)
    assert np.abs(circumferential[mid]).max() > 0.05, np.abs(circumferential[mid]).max()


def _row(problem, level, dofs, **values):
    return {
        "problem": problem,
        "level": level,
        "dofs": dofs,
        "elements": dofs // 5,
        "newton_iterations": 9,
        "cutbacks": 0,
        "wall_s": 1.0,
        **values,
    }


def test_study_outputs_judge_convergence_per_quantity(tmp_path):
    """The study's verdict: a length converges when the last refinement moved it by <= 0.05 mm, a
    volume when it changed by <= 3 x 0.05 mm / r relatively (r: the equivalent sphere's radius,
    7.54 mm for 1796 mm^3: 1.99 %, i.e. 35.7 mm^3); the finest level gives the summary's keys
    (``p1_endpoint_mm``, ``p3_apex_endo_z_mm``, ...); rows may come in any order."""
    rows = [
        _row(
            3,
            2.0,
            60000,
            p3_apex_endo_z_mm=-12.30,
            p3_apex_epi_z_mm=-15.40,
            p3_cavity_volume_mm3=1796.0,
        ),
        _row(
            3,
            1.0,
            15000,
            p3_apex_endo_z_mm=-12.34,
            p3_apex_epi_z_mm=-15.46,
            p3_cavity_volume_mm3=1760.0,
        ),
        _row(1, 1.0, 1464, p1_endpoint_x_mm=9.18, p1_endpoint_y_mm=0.5, p1_endpoint_z_mm=4.15),
        _row(1, 0.5, 3187, p1_endpoint_x_mm=9.17, p1_endpoint_y_mm=0.5, p1_endpoint_z_mm=4.16),
    ]
    json_path, csv_path, png_path = land2015.write_study(tmp_path, rows)
    payload = json.loads(json_path.read_text())
    assert payload["p1_endpoint_mm"] == [9.17, 0.5, 4.16] and payload["p1_dofs"] == 3187
    assert payload["p3_apex_endo_z_mm"] == -12.30 and payload["p3_dofs"] == 60000
    verdict = {key: entry["converged"] for key, entry in payload["convergence"]["p3"].items()}
    assert verdict == {
        "p3_apex_endo_z_mm": True,
        "p3_apex_epi_z_mm": False,
        "p3_cavity_volume_mm3": False,
    }
    endo = payload["convergence"]["p3"]["p3_apex_endo_z_mm"]
    assert endo["last_change"] == pytest.approx(0.04) and endo[
        "difference_from_reference"
    ] == pytest.approx(0.047)
    near = land2015.convergence([rows[1] | {"p3_cavity_volume_mm3": 1761.0}, rows[0]])
    assert near["p3_cavity_volume_mm3"]["converged"]  # 35.0 mm^3
    assert [line.split(",")[1] for line in csv_path.read_text().splitlines()[1:]] == [
        "1",
        "0.5",
        "1",
        "2",
    ]
    assert png_path.stat().st_size > 10_000


@pytest.mark.slow
def test_refinement_study_converges_to_the_reference(tmp_path):
    """``cardiocal verify land2015``: every quantity changes by less than 0.05 mm (volumes: the same
    relative to the cavity size) over the last refinement, the changes shrink, and the converged
    values agree with the reference to within the benchmark's spread (0.1 mm, 0.5 % volume)."""
    from cardiocal.verification.verify import land2015 as verify_land2015

    payload = json.loads(verify_land2015(tmp_path).read_text())
    for problem in ("p1", "p2", "p3"):
        for key, entry in payload["convergence"][problem].items():
            assert entry["converged"], (key, entry)
            if entry["reference"] is not None:
                tolerance = 0.005 * abs(entry["reference"]) if key.endswith("_mm3") else 0.1
                assert abs(entry["difference_from_reference"]) < tolerance, (key, entry)
    study = payload["study"]
    for key in ("p2_apex_endo_z_mm", "p3_apex_endo_z_mm", "p1_endpoint_z_mm"):
        values = [row[key] for row in study if key in row]
        changes = np.abs(np.diff(values))
        assert changes[-1] < changes[0], (key, values)
    for key in (
        "p1_endpoint_mm",
        "p2_apex_endo_z_mm",
        "p3_cavity_volume_mm3",
        "p1_dofs",
        "p2_dofs",
        "p3_dofs",
    ):
        assert key in payload
    assert (tmp_path / "land2015_convergence.png").stat().st_size > 10_000
