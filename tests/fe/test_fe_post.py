"""Post-processing on the tube under Rivlin's exact extension-torsion field."""

import meshio
import numpy as np
import pytest

from cardiocal.errors import InputError
from cardiocal.fe import (
    NeoHookean,
    PrescribedDisplacement,
    cavity_volume,
    cylindrical_components,
    evaluate,
    line_points,
    reaction,
    solve_quasistatic,
    write_hdf5,
    write_xdmf,
)
from cardiocal.io import Meta
from cardiocal.verification import RivlinExtensionTorsion

EXACT = RivlinExtensionTorsion(10.0, 20.0, 30.0, 1.2, np.deg2rad(20.0) / 30.0, inner_radius_mm=10.0)


@pytest.fixture(scope="module")
def tube_solution(tube_mesh):
    bc = [
        PrescribedDisplacement(face, lambda X, t: EXACT.displacement(X, t))
        for face in ("bottom", "top")
    ]
    return solve_quasistatic(tube_mesh, NeoHookean(10.0), bc, [0.5, 1.0])


def test_reaction_matches_exact(tube_solution):
    force, moment = reaction(tube_solution, "top")
    assert force[2] == pytest.approx(EXACT.axial_force_mn, rel=2e-4)
    assert moment[2] == pytest.approx(EXACT.torque_mn_mm, rel=2e-4)


def test_cavity_volume_follows_the_inner_radius(tube_solution):
    reference = cavity_volume(tube_solution, "inner", step=None)
    assert reference == pytest.approx(np.pi * 10.0**2 * 30.0, rel=2e-4)  # P2 geometry of the circle
    deformed = cavity_volume(tube_solution, "inner")
    ratio = EXACT.stretch * EXACT.deformed_inner_radius_mm**2 / 10.0**2
    assert deformed / reference == pytest.approx(ratio, rel=5e-4)  # FE radius error at h = 6 mm
    # the outer surface's normals point away from its "cavity": the same formula gives minus its
    # volume
    outer = -cavity_volume(tube_solution, "outer")
    assert outer == pytest.approx(
        np.pi * float(EXACT.radius(20.0)) ** 2 * EXACT.stretch * 30.0, rel=1e-3
    )


def test_point_values_strain_and_stress(tube_solution):
    points = line_points((11.0, 0.5, 15.0), (19.0, 0.5, 15.0), 6)
    values = evaluate(tube_solution, points)
    np.testing.assert_allclose(values.displacement_mm, EXACT.displacement(points).T, atol=2e-3)
    x = points + values.displacement_mm.T
    stress = cylindrical_components(values.cauchy_kpa, x, (0, 0, 0), (0, 0, 1))
    r = np.hypot(x[0], x[1])
    # sigma_theta_z = mu lambda r psi (exact)
    np.testing.assert_allclose(stress[:, 1, 2], 10.0 * 1.2 * r * EXACT.twist_rad_per_mm, rtol=1e-2)
    strain = cylindrical_components(values.green_lagrange, points, (0, 0, 0), (0, 0, 1))
    # C_ZZ = F_tZ^2 + F_zZ^2 = (r psi)^2 + lambda^2
    np.testing.assert_allclose(
        strain[:, 2, 2], 0.5 * ((r * EXACT.twist_rad_per_mm) ** 2 + 1.2**2 - 1.0), atol=2e-3
    )
    with pytest.raises(InputError, match="outside the reference mesh"):
        evaluate(tube_solution, np.array([[0.0], [0.0], [15.0]]))


def test_cylindrical_components_of_a_known_tensor():
    points = np.array([[0.0], [2.0], [5.0]])  # on the +y side: e_r = e_y, e_theta = -e_x
    T = np.arange(9.0).reshape(1, 3, 3)
    C = cylindrical_components(T, points, (0, 0, 0), (0, 0, 1))
    Q = np.array([[0, 1, 0], [-1, 0, 0], [0, 0, 1]])
    np.testing.assert_allclose(C[0], Q @ T[0] @ Q.T)


def test_xdmf_time_series(tube_solution, tmp_path):
    path = write_xdmf(tmp_path / "tube.xdmf", tube_solution)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tube.h5", "tube.xdmf"]
    with meshio.xdmf.TimeSeriesReader(path) as reader:
        points, cells = reader.read_points_cells()
        assert cells[0].type == "tetra10" and reader.num_steps == 2
        t, point_data, cell_data = reader.read_data(1)
    assert t == 1.0
    np.testing.assert_allclose(point_data["displacement_mm"], tube_solution.displacement_mm[1])
    assert cell_data["cauchy_kpa"][0].shape == (tube_solution.space.n_elements, 9)


def test_hdf5_result(tube_solution, tmp_path):
    import h5py

    path = write_hdf5(tmp_path / "tube.h5", tube_solution, Meta(params={"case": "tube"}))
    with h5py.File(path) as handle:
        assert handle["displacement_mm"].attrs["units"] == "mm"
        np.testing.assert_array_equal(handle["displacement_mm"][...], tube_solution.displacement_mm)
        assert handle["mesh/tetra10"].shape == (tube_solution.space.n_elements, 10)
        assert "config_hash" in handle["meta"].attrs
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tube.h5"]


def test_node_jacobians_are_exact_for_a_homogeneous_deformation(tube_mesh):
    """u = (A - I) X is in the P2 space, so J = det A at every node and centroid, to round-off."""
    from cardiocal.fe.post import node_jacobians

    A = np.array([[1.1, 0.2, 0.0], [0.0, 0.9, 0.1], [0.05, 0.0, 1.2]])
    J = node_jacobians(tube_mesh, tube_mesh.doflocs.T @ (A - np.eye(3)).T)
    assert J.shape == (tube_mesh.t.shape[1], 11)
    np.testing.assert_allclose(J, np.linalg.det(A), rtol=0, atol=1e-12)


def test_a_fold_between_the_quadrature_points_is_seen_at_the_nodes():
    """One 10-node tetrahedron whose edge node (0, 1) moves by d along the edge: u_x = d N_01 with
    N_01 = 4 L0 L1, so J = 1 + 4 d (L0 - L1): 1 - 4 d at vertex 1 (-0.2 for d = 0.3), but at least
    1 - 4 d (a - b) = 0.46 at the 4-point rule's points (barycentric a = 0.585, b = 0.138), where
    the solver checks J > 0."""
    from skfem import CellBasis, ElementTetP2, MeshTet, MeshTet2

    from cardiocal.fe.post import node_jacobians

    mesh = MeshTet2.from_mesh(
        MeshTet(
            np.array([[0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]),
            np.array([[0], [1], [2], [3]]),
        )
    )
    d = 0.3
    edge_node = int(np.argmin(np.linalg.norm(mesh.doflocs.T - [0.5, 0.0, 0.0], axis=1)))
    u = np.zeros((mesh.doflocs.shape[1], 3))
    u[edge_node, 0] = d
    J = node_jacobians(mesh, u)
    vertex_1 = int(np.argmin(np.linalg.norm(ElementTetP2().doflocs - [1.0, 0.0, 0.0], axis=1)))
    assert J[0, vertex_1] == pytest.approx(1.0 - 4.0 * d, abs=1e-12)
    four_point = CellBasis(mesh, ElementTetP2(), intorder=2)
    grad = np.stack([four_point.interpolate(np.ascontiguousarray(u[:, i])).grad for i in range(3)])
    J_quadrature = np.linalg.det(np.moveaxis(grad, (0, 1), (-2, -1)) + np.eye(3))
    a, b = (5 + 3 * np.sqrt(5)) / 20, (5 - np.sqrt(5)) / 20
    assert J_quadrature.min() == pytest.approx(1.0 - 4.0 * d * (a - b), abs=1e-12)


def test_no_element_folds_under_the_exact_isochoric_field(tube_solution):
    """Rivlin's field keeps J = 1; the mixed P2/P1 solution's J at the nodes stays near it."""
    from cardiocal.fe.post import folded_elements

    folds = folded_elements(tube_solution)
    assert folds.folded_steps.size == 0
    assert np.all(np.abs(folds.min_jacobian - 1.0) < 0.05), folds.min_jacobian


def test_every_point_inside_the_mesh_is_found_and_none_outside():
    """A slab meshed at 8 mm, sampled on a 1 mm grid of its mid-plane 0.5 mm in from its faces and
    beyond them: the element nearest by centroid need not hold a point (a sliver's centroid lies far
    from its faces), so the search must reach past the nearest 16 (two such points were dropped)."""
    from cardiocal.fe import Fixed
    from cardiocal.fe.post import find_elements, interpolate_p2
    from cardiocal.mesh import primitives

    mesh = primitives.beam(66.0, 10.0, 66.0, 8.0).translated((-33.0, -5.0, -33.0))
    solution = solve_quasistatic(mesh, NeoHookean(10.0), [Fixed("zmin")], [1.0])
    x, z = np.meshgrid(np.arange(-39.5, 40.0), np.arange(-39.5, 40.0))
    points = np.stack([x.ravel(), np.zeros(x.size), z.ravel()])
    cells, local = find_elements(solution, points)
    inside = (np.abs(points[0]) < 33.0) & (np.abs(points[2]) < 33.0)
    np.testing.assert_array_equal(cells >= 0, inside)
    # the found reference coordinates map back onto the points (the nodes' own positions as field)
    mapped, _ = interpolate_p2(
        solution.space,
        solution.space.nodes_mm.T[None],
        (cells[inside], local[:, inside]),
        gradient=False,
    )
    np.testing.assert_allclose(mapped[0].T, points[:, inside], atol=1e-8)
