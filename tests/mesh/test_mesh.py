"""Tagged 10-node mesh of the digital phantom: volumes, tags, skfem loading, import through
meshio."""

from __future__ import annotations

from pathlib import Path

import meshio
import numpy as np
import pytest

from cardiocal.errors import ConvergenceError, InputError
from cardiocal.imaging.segment import read_stack
from cardiocal.mesh import TAGS, PhantomMesh, cavity_volume_ml, import_mesh, load_phantom_mesh
from cardiocal.mesh.stage import run_build_mesh, run_segment_mri
from cardiocal.mesh.tetra import EDGES, jacobian_minimum, jacobian_ratio, straighten_distorted
from cardiocal.synth.phantom import PhantomGeometry

REPO = Path(__file__).resolve().parents[2]
STACK = REPO / "data" / "raw" / "mri" / "short_axis.nii.gz"


def _config() -> dict:
    import yaml

    return yaml.safe_load((REPO / "config" / "config.yaml").read_text())["mesh"]


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """The workflow's two steps with the shipped config (default preset), into a temporary
    folder."""
    folder = tmp_path_factory.mktemp("mesh")
    config = _config()
    run_segment_mri(
        STACK,
        folder / "mask.nii.gz",
        folder / "level.nii.gz",
        folder / "seg.json",
        config["segmentation"],
        {},
    )
    settings = {**config["surface"], **config["presets"]["default"]}
    table = run_build_mesh(
        "segmentation",
        folder / "level.nii.gz",
        folder / "phantom.h5",
        folder / "phantom.vtu",
        folder / "quality.csv",
        settings,
        {},
        {},
    )
    return folder, table, PhantomMesh.read_h5(folder / "phantom.h5")


@pytest.fixture(scope="module")
def geometry(truth) -> PhantomGeometry:
    return PhantomGeometry.from_truth(truth)


def test_cavity_volumes_within_3_percent(built, geometry):
    _, _, mesh = built
    truth_ml = geometry.volumes_ml()
    got = mesh.volumes_ml()
    for name in ("lv_cavity", "rv_cavity", "solid"):
        assert got[name] == pytest.approx(truth_ml[name], rel=0.03), name


def test_default_preset_is_ci_sized_and_valid(built):
    _, table, mesh = built
    assert 2000 <= table["elements"] <= 8000
    assert table["inverted_elements"] == 0
    assert jacobian_minimum(mesh.nodes_mm, mesh.tetra10).min() > 0  # curved elements too
    assert (
        table["min_jacobian_ratio"] > _config()["surface"]["min_jacobian_ratio"]
    )  # none nearly folded
    assert table["min_dihedral_deg"] > 5.0
    assert table["radius_ratio_p5"] > 0.4


def _tet10_with_edge_node_at(fraction: float) -> tuple[np.ndarray, np.ndarray]:
    """The unit tetra10 with the node of edge (0, 1) at ``fraction`` of the edge from corner 0."""
    corners = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    points = np.vstack([corners, [(corners[i] + corners[j]) / 2 for i, j in EDGES]])
    points[4] = fraction * corners[1]
    return points, np.arange(10)[None, :]


def test_jacobian_ratio_is_the_edge_derivative_at_the_corner():
    """Node (0, 1) at s of its edge: along the edge x(t) = t (2 t - 1) + 4 t (1 - t) s, so dx/dt at
    corner 0 is 4 s - 1, and so is the curved det there over the straight element's."""
    for fraction in (0.5, 0.4, 0.275, 0.2):
        points, tets = _tet10_with_edge_node_at(fraction)
        assert jacobian_ratio(points, tets)[0] == pytest.approx(4 * fraction - 1, abs=1e-12)


def test_straighten_distorted_moves_only_nearly_folded_elements():
    points, tets = _tet10_with_edge_node_at(0.275)  # ratio 0.1: curving nearly folds corner 0
    kept = straighten_distorted(points, tets, min_ratio=0.05)
    assert np.array_equal(kept, points)
    straightened = straighten_distorted(points, tets, min_ratio=0.2)
    assert straightened[4] == pytest.approx([0.5, 0.0, 0.0])
    assert jacobian_ratio(straightened, tets)[0] == pytest.approx(1.0)
    inverted, _ = _tet10_with_edge_node_at(0.2)  # ratio -0.2: the default straightens it too
    assert jacobian_ratio(straighten_distorted(inverted, tets), tets)[0] == pytest.approx(1.0)


def test_tags_on_their_planes_and_surfaces(built, geometry):
    _, _, mesh = built
    x = mesh.nodes_mm
    faces = {tag: mesh.boundaries[tag] for tag in TAGS}
    assert all(len(f) > 0 for f in faces.values())
    # the five tags partition the boundary
    from cardiocal.mesh.tags import boundary_facets

    every = {tuple(sorted(f[:3])) for f in boundary_facets(x, mesh.tetra10).tolist()}
    tagged = [tuple(sorted(f[:3])) for tag in TAGS for f in faces[tag].tolist()]
    assert len(tagged) == len(set(tagged)) == len(every) and set(tagged) == every
    # planes: exactly flat, outward normals +z (base) and -z (apex), apex disk radius 12 mm
    assert mesh.base_z_mm == pytest.approx(0.0, abs=1e-9) and mesh.apex_z_mm == pytest.approx(
        -70.0, abs=1e-9
    )
    for tag, z, sign in (("base", 0.0, 1.0), ("apex", -70.0, -1.0)):
        nodes = x[np.unique(faces[tag])]
        assert np.abs(nodes[:, 2] - z).max() < 1e-6
        a, b, c = (x[faces[tag][:, i]] for i in range(3))
        assert np.all(sign * np.cross(b - a, c - a)[:, 2] > 0)
    apex_radius = np.linalg.norm(x[np.unique(faces["apex"])][:, :2], axis=1).max()
    assert apex_radius == pytest.approx(12.0, abs=1.0)
    # walls: nodes on the truth quadrics they belong to (95 % within 0.5 mm, all within one voxel
    # diagonal: the blur rounds the acute horns of the RV crescent)
    surfaces = {
        "lv_endo": ("lv_inner",),
        "rv_endo": ("rv_inner", "lv_outer"),
        "epi": ("lv_outer", "rv_outer"),
    }
    for tag, names in surfaces.items():
        nodes = x[np.unique(faces[tag])]
        gap = np.min([geometry.distance_to(n, nodes) for n in names], axis=0)
        assert np.percentile(gap, 95) < 0.5 and gap.max() < np.linalg.norm([1.3, 1.0, 2.0]), tag


def test_caps_close_the_cavities(built):
    _, _, mesh = built
    for cavity, loop in mesh.caps.items():
        ring = mesh.nodes_mm[loop]
        assert np.abs(ring[:, 2] - mesh.base_z_mm).max() < 1e-6
        xy = ring[:, :2]
        area = 0.5 * np.sum(xy[:, 0] * np.roll(xy[:, 1], -1) - np.roll(xy[:, 0], -1) * xy[:, 1])
        assert area > 0, cavity  # counter-clockwise from +z
    # LV opening is the circle of radius 18 mm around the long axis
    lv_ring = mesh.nodes_mm[mesh.caps["lv"]]
    assert np.linalg.norm(lv_ring[:, :2], axis=1).mean() == pytest.approx(18.0, abs=0.5)


def test_volume_formula_is_exact_under_deformation(built):
    """Scaling about a point of the base plane scales every divergence-theorem volume by s^3;
    a rigid rotation about z and a translation in the base plane leave them unchanged."""
    _, _, mesh = built
    ref = mesh.volumes_ml()
    scaled = mesh.volumes_ml(1.1 * mesh.nodes_mm)
    for name in ref:
        assert scaled[name] == pytest.approx(1.331 * ref[name], rel=1e-10)
    angle = 0.4
    rotation = np.array(
        [[np.cos(angle), -np.sin(angle), 0], [np.sin(angle), np.cos(angle), 0], [0, 0, 1]]
    )
    moved = mesh.volumes_ml(mesh.nodes_mm @ rotation.T + [3.0, -2.0, 0.0])
    for name in ref:
        assert moved[name] == pytest.approx(ref[name], rel=1e-10)


def test_load_phantom_mesh_for_skfem(built):
    from skfem import Basis, ElementTetP2, FacetBasis, Functional

    folder, _, stored = built
    mesh, extra = load_phantom_mesh(folder / "phantom.h5")
    assert set(mesh.boundaries) == set(TAGS)
    for tag in TAGS:
        assert len(mesh.boundaries[tag]) == len(stored.boundaries[tag])
    # node map: the file's nodes are skfem's doflocs
    assert np.allclose(mesh.doflocs[:, extra["node_of_file_node"]].T, stored.nodes_mm)

    @Functional
    def one(w):
        return 1.0 + 0.0 * w.x[0]

    @Functional
    def x_dot_n(w):
        return (w.x[0] * w.n[0] + w.x[1] * w.n[1] + w.x[2] * w.n[2]) / 3.0

    volume = one.assemble(Basis(mesh, ElementTetP2(), intorder=4)) / 1000.0
    assert volume == pytest.approx(extra["volumes_ml"]["solid"], rel=1e-9)
    # skfem's own surface integral over the LV endocardium agrees with cavity_volume_ml
    endo = x_dot_n.assemble(
        FacetBasis(mesh, ElementTetP2(), facets=mesh.boundaries["lv_endo"], intorder=4)
    )
    x = mesh.doflocs.T
    lv = cavity_volume_ml(x, extra["facets6"]["lv_endo"], extra["caps"]["lv"])
    from cardiocal.mesh.measure import cap_flux

    assert lv == pytest.approx((cap_flux(x, extra["caps"]["lv"]) - endo) / 1000.0, rel=1e-9)
    assert lv == pytest.approx(extra["volumes_ml"]["lv_cavity"], rel=1e-12)


def test_node_ordering_is_meshio_tetra10(built):
    """Edge node 4 + k lies on edge EDGES[k]: at its midpoint unless the edge is a curved boundary
    edge."""
    _, _, mesh = built
    curved = np.unique(np.concatenate([mesh.boundaries[t][:, 3:] for t in TAGS]))
    checked = 0
    for k, (i, j) in enumerate(EDGES):
        t = mesh.tetra10[~np.isin(mesh.tetra10[:, 4 + k], curved)]
        mid = 0.5 * (mesh.nodes_mm[t[:, i]] + mesh.nodes_mm[t[:, j]])
        assert np.abs(mesh.nodes_mm[t[:, 4 + k]] - mid).max() < 1e-9
        checked += len(t)
    assert checked > 3 * len(mesh.tetra10)


def _with_physical_groups(mesh: PhantomMesh) -> meshio.Mesh:
    data = mesh.to_meshio()
    codes = data.cell_data["tag"]
    data.cell_data = {"gmsh:physical": codes, "gmsh:geometrical": codes}
    data.field_data = {tag: np.array([i + 1, 2]) for i, tag in enumerate(TAGS)}
    data.cell_sets = {}
    return data


@pytest.mark.parametrize("suffix", [".msh", ".inp", ".vtu"])  # (.xdmf: see the linear test)
def test_import_through_meshio_keeps_tags_and_volumes(built, tmp_path, suffix):
    _, _, mesh = built
    path = tmp_path / f"user{suffix}"
    names = {tag: tag for tag in TAGS}
    if suffix == ".msh":
        meshio.write(path, _with_physical_groups(mesh), file_format="gmsh22", binary=False)
    elif suffix in (".vtu", ".xdmf"):
        data = mesh.to_meshio()
        data.cell_sets = {}
        meshio.write(path, data)
        names = {tag: f"tag-{i + 1}" for i, tag in enumerate(TAGS)}  # integer cell data -> sets
    else:
        data = mesh.to_meshio()
        data.cell_data = {}
        meshio.write(path, data)
    imported = import_mesh(path, names)
    for tag in TAGS:
        assert {tuple(sorted(f[:3])) for f in imported.boundaries[tag].tolist()} == {
            tuple(sorted(f[:3])) for f in mesh.boundaries[tag].tolist()
        }, tag
    for name, value in mesh.volumes_ml().items():
        assert imported.volumes_ml()[name] == pytest.approx(value, rel=1e-9), name


@pytest.mark.parametrize("suffix", [".inp", ".xdmf"])  # meshio 5.3.5 cannot read mixed tetra10 XDMF
def test_import_of_linear_tetrahedra(built, tmp_path, suffix):
    """A 4-node mesh is raised to 10 nodes (straight edges, so the cavities lose the 1-2 % the
    curved boundary edges recover): same tags, volumes within 3 %."""
    _, _, mesh = built
    cells = [("tetra", mesh.tetra10[:, :4])] + [
        ("triangle", mesh.boundaries[t][:, :3]) for t in TAGS
    ]
    sets = {
        t: [np.array([], int)]
        + [np.arange(len(mesh.boundaries[s])) if s == t else np.array([], int) for s in TAGS]
        for t in TAGS
    }
    used = np.unique(mesh.tetra10[:, :4])
    remap = np.full(len(mesh.nodes_mm), -1)
    remap[used] = np.arange(len(used))
    codes = [np.zeros(len(mesh.tetra10), int)] + [
        np.full(len(mesh.boundaries[t]), i + 1) for i, t in enumerate(TAGS)
    ]
    if suffix == ".inp":
        linear = meshio.Mesh(mesh.nodes_mm[used], [(k, remap[c]) for k, c in cells], cell_sets=sets)
        names = {}
    else:
        linear = meshio.Mesh(
            mesh.nodes_mm[used], [(k, remap[c]) for k, c in cells], cell_data={"tag": codes}
        )
        names = {tag: f"tag-{i + 1}" for i, tag in enumerate(TAGS)}
    path = tmp_path / f"linear{suffix}"
    meshio.write(path, linear)
    imported = import_mesh(path, names)
    assert imported.tetra10.shape == mesh.tetra10.shape
    for name, value in mesh.volumes_ml().items():
        assert imported.volumes_ml()[name] == pytest.approx(value, rel=0.03), name


def test_import_switch_of_the_stage(built, tmp_path):
    """mesh.source 'file': the stage writes the same tagged mesh file from a user's .msh."""
    folder, table, mesh = built
    user = tmp_path / "user.msh"
    meshio.write(user, _with_physical_groups(mesh), file_format="gmsh22", binary=False)
    out = [tmp_path / n for n in ("p.h5", "p.vtu", "q.csv")]
    imported_table = run_build_mesh("file", user, *out, {}, {tag: tag for tag in TAGS}, {})
    assert imported_table["elements"] == table["elements"]
    again = PhantomMesh.read_h5(out[0])
    assert again.source == str(user)
    for name, value in mesh.volumes_ml().items():
        assert again.volumes_ml()[name] == pytest.approx(value, rel=1e-9)
    assert meshio.read(out[1]).cells_dict["tetra10"].shape == mesh.tetra10.shape


def test_import_errors_name_file_and_tag(built, tmp_path):
    _, _, mesh = built
    path = tmp_path / "user.inp"
    data = mesh.to_meshio()
    data.cell_data = {}
    meshio.write(path, data)
    with pytest.raises(InputError) as error:
        import_mesh(path, {"lv_endo": "LV_ENDOCARDIUM"})
    message = str(error.value)
    assert (
        str(path) in message
        and "tags.lv_endo" in message
        and "LV_ENDOCARDIUM" in message
        and "\n" not in message
    )
    with pytest.raises(InputError):
        import_mesh(tmp_path / "missing.msh", {})
    out = [tmp_path / n for n in ("p.h5", "p.vtu", "q.csv")]
    with pytest.raises(InputError):
        run_build_mesh("file", path, *out, {}, {"epi": "EPICARDIUM"}, {})
    assert not any(p.exists() for p in out)


def test_too_coarse_a_mesh_is_refused(built):
    """An element size above the RV cavity tip's width bridges it: refused, not silently wrong."""
    from cardiocal.mesh import MeshSettings, build_mesh

    folder, _, _ = built
    level_image = read_stack(folder / "level.nii.gz")
    import SimpleITK as sitk

    with pytest.raises(ConvergenceError, match="too coarse"):
        build_mesh(
            sitk.GetArrayFromImage(level_image),
            level_image,
            MeshSettings(element_size_mm=7.0, surface_grid_mm=1.5),
        )


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_other_noise_seeds(truth, geometry, tmp_path, seed):
    """Re-synthesized stacks (other noise, bubbles): volumes within 3 %, Dice >= 0.95."""
    from cardiocal.imaging.segment import SegmentationParams, dice, segment
    from cardiocal.synth.phantom import MriProtocol, synthesize, truth_masks

    (stack,) = synthesize(truth, tmp_path, seed)
    config = _config()
    seg = segment(stack, SegmentationParams.from_config(config["segmentation"]))
    assert dice(seg.mask, truth_masks(geometry, MriProtocol.from_truth(truth))["solid"]) >= 0.95
    run_segment_mri(
        stack,
        tmp_path / "m.nii.gz",
        tmp_path / "l.nii.gz",
        tmp_path / "s.json",
        config["segmentation"],
        {},
    )
    settings = {**config["surface"], **config["presets"]["default"]}
    run_build_mesh(
        "segmentation",
        tmp_path / "l.nii.gz",
        tmp_path / "p.h5",
        tmp_path / "p.vtu",
        tmp_path / "q.csv",
        settings,
        {},
        {},
    )
    got, expected = PhantomMesh.read_h5(tmp_path / "p.h5").volumes_ml(), geometry.volumes_ml()
    for name in expected:
        assert got[name] == pytest.approx(expected[name], rel=0.03), name


@pytest.mark.slow
def test_paper_preset_near_mesh_b(tmp_path):
    """The `paper` preset gives about mesh-B's 85,515 ten-node tetrahedra, volumes within 3 %."""
    config = _config()
    run_segment_mri(
        STACK,
        tmp_path / "m.nii.gz",
        tmp_path / "l.nii.gz",
        tmp_path / "s.json",
        config["segmentation"],
        {},
    )
    settings = {**config["surface"], **config["presets"]["paper"]}
    table = run_build_mesh(
        "segmentation",
        tmp_path / "l.nii.gz",
        tmp_path / "p.h5",
        tmp_path / "p.vtu",
        tmp_path / "q.csv",
        settings,
        {},
        {},
    )
    assert table["elements"] == pytest.approx(85515, rel=0.15)
    assert table["inverted_elements"] == 0
