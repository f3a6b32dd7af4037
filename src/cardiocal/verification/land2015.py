"""The cardiac-mechanics benchmark of Land et al. (2015, Proc. R. Soc. A 471:
20150641), problems 1-3.

Problem 1: beam [0, 10] x [0, 1] x [0, 1] mm, transversely isotropic Guccione law (C = 2 kPa,
bf = 8, bt = 2, bfs = 4, fibres along x), the face x = 0 clamped, follower pressure 0.004 kPa on
the bottom face z = 0. Reported: the deformed position of the point (10, 0.5, 1) mm.

Problem 2: truncated ellipsoid (:class:`~cardiocal.fe.fibres.TruncatedEllipsoid`: endocardium
r_s = 7, r_l = 17 mm, epicardium 10, 20 mm, base plane z = 5 mm), isotropic Guccione law
(C = 10 kPa, bf = bt = bfs = 1), base fixed, endocardial pressure 10 kPa. Problem 3: the same
ventricle, Guccione law as problem 1 with the rule-based fibres (helix angle +90 degrees at the
endocardium to -90 at the epicardium, :func:`~cardiocal.fe.fibres.ellipsoid_fibres`), active
tension 60 kPa along the fibres and endocardial pressure 15 kPa, both ramped together. Reported:
the deformed z of the endocardial apex (0, 0, -17) and epicardial apex (0, 0, -20), and the
cavity volume (bounded by the endocardium and the base plane).

Formulation: exactly incompressible Taylor-Hood P2/P1 (pressure as Lagrange multiplier), curved
10-node tetrahedra; no penalty. The ventricle is meshed with cardiac-geometries-core
(``lv_ellipsoid_flat_base``; its long axis x, apex at x = +r_l, base at x = -5, is turned onto
Land's axes, z = -x); its linear tetrahedra are raised to 10 nodes with the edge nodes of the
endocardial, epicardial and ring edges moved onto the exact surfaces.

Reference values (:data:`REFERENCE`): the Simula-FEniCS entry of the benchmark (S. Pezzuto, one
of the participating codes; P2/P1 Taylor-Hood, its finest meshes: problem 1 in 3D, problems 2
and 3 in the axisymmetric formulation), file ``summary_results.txt`` of
github.com/finsberg/mechbench (the entry's code; "Code availability:
bitbucket.org/peppu/mechbench"). The paper's own figures could not be read here; the same entry's
full-3D results on its finest mesh differ from these by at most 0.02 mm and 0.1 % in
volume (same file).
"""

from __future__ import annotations

import tempfile
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import meshio
import numpy as np
from skfem import MeshTet, MeshTet2

from cardiocal.errors import InputError
from cardiocal.fe.boundary import BoundaryCondition, Fixed, Pressure
from cardiocal.fe.cardiac_laws import ActiveStress, CardiacModel, Guccione
from cardiocal.fe.fibres import TruncatedEllipsoid, ellipsoid_fibres, uniform_fibres
from cardiocal.fe.post import cavity_volume, evaluate
from cardiocal.fe.solver import Options, Problem, Solution
from cardiocal.mesh import primitives

#: Simula-FEniCS entry (Pezzuto), finest levels of ``summary_results.txt`` in
#: github.com/finsberg/mechbench: problem 1 P2 ndiv 16 (440,235 dofs); problems 2 and 3 axisymmetric
#: P2 ndiv 64 (773,146 and 1,116,576 dofs)
REFERENCE = {
    "p1_endpoint_mm": (9.1767, None, 4.1690),
    "p2_apex_endo_z_mm": -26.612,
    "p2_apex_epi_z_mm": -28.279,
    "p2_cavity_volume_mm3": 10734.34,
    "p3_apex_endo_z_mm": -12.347,
    "p3_apex_epi_z_mm": -15.452,
    "p3_cavity_volume_mm3": 1795.89,
}
REFERENCE_SOURCE = (
    "Land et al. 2015 benchmark, Simula-FEniCS entry (S. "
    "Pezzuto), github.com/finsberg/mechbench summary_results.txt"
)

ENDPOINT_MM = (10.0, 0.5, 1.0)
#: a fresh factorisation every Newton iteration: with the follower pressure's unsymmetric tangent,
#: GMRES preconditioned by an earlier factorisation stalled (60 iterations, then refactorised)
OPTIONS = Options(reuse_factorisation=False)
#: quadrature order of each problem: problem 3's fibre angle turns by 180 degrees across the wall
#: (one or two elements thick), and the 4-point rule misses it (measured at ndiv 1: cavity volume
#: 1990 mm^3 with 4 points, 1776 with 11, reference 1796)
QUADRATURE = {1: 2, 2: 2, 3: 4}
VENTRICLE = TruncatedEllipsoid()


@dataclass(frozen=True)
class BenchmarkRun:
    """One problem on one mesh: the reported quantities, the mesh, solver effort and time."""

    problem: int
    level: float  # problem 1: element size h (mm); problems 2, 3: cardiac-geometries-core ndiv
    values: dict[str, float | list[float]]
    dofs: int
    elements: int
    newton_iterations: int
    cutbacks: int
    wall_s: float
    solution: Solution = field(repr=False, compare=False)


def ellipsoid_mesh(
    ndiv: float, psize_mm: float = 3.0, geometry: TruncatedEllipsoid = VENTRICLE
) -> MeshTet2:
    """The benchmark ventricle as a curved MeshTet2 with boundaries ``base``,
    ``endocardium``, ``epicardium``.

    cardiac-geometries-core meshes it with element size ``psize_mm / ndiv`` at the base and half of
    that at the apex; its gmsh model is revolved in four quarters, so the mesh is symmetric under
    quarter turns about the long axis.
    """
    import cardiac_geometries_core as cgc

    if not ndiv > 0:
        raise InputError(None, "ndiv", f"must be positive, got {ndiv}")
    with tempfile.TemporaryDirectory() as tmp:
        path = cgc.lv_ellipsoid_flat_base(
            Path(tmp) / "lv.msh",
            r_short_endo=geometry.short_endo_mm,
            r_short_epi=geometry.short_epi_mm,
            r_long_endo=geometry.long_endo_mm,
            r_long_epi=geometry.long_epi_mm,
            quota_base=-geometry.base_z_mm,
            psize=psize_mm,
            ndiv=ndiv,
        )
        data = meshio.read(path)
    xc = np.asarray(data.points, float)
    # cardiac-geometries-core axes (long axis x, apex at +x) onto Land's (apex at -z):
    # a proper rotation
    points = np.stack([xc[:, 2], xc[:, 1], -xc[:, 0]])
    tets = np.asarray(data.cells_dict["tetra"], np.int64)
    used = np.unique(tets)
    renumber = np.full(points.shape[1], -1)
    renumber[used] = np.arange(used.size)
    linear = MeshTet(points[:, used], renumber[tets].T)
    return _curved(linear, geometry)


def _curved(linear: MeshTet, geometry: TruncatedEllipsoid) -> MeshTet2:
    """10-node mesh from the linear one; boundary edge nodes on the exact surfaces; tagged faces."""
    p = linear.p
    tol = 1e-6
    facets = linear.boundary_facets()
    corners = p[:, linear.facets[:, facets]]  # (3, 3 corners, nf)
    on_base = np.all(np.abs(corners[2] - geometry.base_z_mm) < tol, axis=0)
    surfaces = {}
    for name, t in (("endocardium", 0.0), ("epicardium", 1.0)):
        rs, rl = geometry.radii(t)
        q = (corners[0] ** 2 + corners[1] ** 2) / rs**2 + corners[2] ** 2 / rl**2
        surfaces[name] = facets[~on_base & np.all(np.abs(q - 1.0) < tol, axis=0)]
    tagged = on_base.sum() + sum(s.size for s in surfaces.values())
    if tagged != facets.size:
        raise InputError(
            None,
            "mesh",
            f"{facets.size - tagged} boundary facets lie on neither the base nor the ellipsoids",
        )
    mids = 0.5 * (p[:, linear.edges[0]] + p[:, linear.edges[1]])
    for name, t in (("endocardium", 0.0), ("epicardium", 1.0)):
        rs, rl = geometry.radii(t)
        edges = np.unique(linear.f2e[:, surfaces[name]])
        m = mids[:, edges]
        ring = np.abs(m[2] - geometry.base_z_mm) < tol
        # ring edges stay in the base plane: scale the radius to the ring's; others
        # scale from the centre
        radial = np.sqrt((1.0 - m[2] ** 2 / rl**2) * rs**2) / np.hypot(m[0], m[1])
        central = 1.0 / np.sqrt((m[0] ** 2 + m[1] ** 2) / rs**2 + m[2] ** 2 / rl**2)
        m[:2] *= np.where(ring, radial, central)
        m[2] *= np.where(ring, 1.0, central)
        mids[:, edges] = m
    doflocs = np.hstack([p, mids])
    mesh = MeshTet2(doflocs, np.vstack([linear.t, p.shape[1] + linear.t2e]))
    return mesh.with_boundaries({"base": facets[on_base], **surfaces})


def apex_nodes(mesh: MeshTet2, geometry: TruncatedEllipsoid = VENTRICLE) -> dict[str, int]:
    """Node indices of the endocardial (0, 0, -r_l,endo) and epicardial (0, 0, -r_l,epi) apex
    (mesh vertices)."""
    out = {}
    for name, z in (("endo", -geometry.long_endo_mm), ("epi", -geometry.long_epi_mm)):
        d = np.linalg.norm(mesh.p - np.array([[0.0], [0.0], [z]]), axis=0)
        k = int(np.argmin(d))
        if d[k] > 1e-9:
            raise InputError(
                None, "mesh", f"no vertex at the {name}cardial apex (nearest {d[k]:.3g} mm away)"
            )
        out[name] = k
    return out


def problem_1(h_mm: float, options: Options) -> Problem:
    """Land et al. 2015 problem 1 on a beam mesh of element size ``h_mm``."""
    mesh = primitives.beam(10.0, 1.0, 1.0, h_mm)
    law = Guccione(c_kpa=2.0, bf=8.0, bt=2.0, bfs=4.0, fibres=uniform_fibres((1.0, 0.0, 0.0)))
    bcs: list[BoundaryCondition] = [Fixed("xmin"), Pressure("zmin", lambda t: 0.004 * t)]
    return Problem(mesh, law, bcs, options)


def problem_2(ndiv: float, options: Options) -> Problem:
    """Land et al. 2015 problem 2 (passive inflation to 10 kPa) on the ventricle mesh of
    level ``ndiv``."""
    mesh = ellipsoid_mesh(ndiv)
    law = Guccione(c_kpa=10.0, bf=1.0, bt=1.0, bfs=1.0, fibres=uniform_fibres())
    bcs: list[BoundaryCondition] = [Fixed("base"), Pressure("endocardium", lambda t: 10.0 * t)]
    return Problem(mesh, law, bcs, options)


def problem_3(ndiv: float, options: Options) -> Problem:
    """Land et al. 2015 problem 3 (15 kPa and 60 kPa active tension, ramped together) on
    level ``ndiv``."""
    mesh = ellipsoid_mesh(ndiv)
    fibres = ellipsoid_fibres(mesh, options.quadrature_order, VENTRICLE, 90.0, -90.0)
    law = CardiacModel(
        Guccione(c_kpa=2.0, bf=8.0, bt=2.0, bfs=4.0, fibres=fibres),
        ActiveStress(lambda t: 60.0 * t, fibres),
    )
    bcs: list[BoundaryCondition] = [Fixed("base"), Pressure("endocardium", lambda t: 15.0 * t)]
    return Problem(mesh, law, bcs, options)


PROBLEMS = {1: problem_1, 2: problem_2, 3: problem_3}
#: load steps of each problem (the solver cuts back on its own where Newton needs it)
STEPS = {1: 4, 2: 10, 3: 10}


def reported(problem: int, solution: Solution) -> dict[str, float | list[float]]:
    """The benchmark's quantities of a converged solution (last load step)."""
    if problem == 1:
        point = np.asarray(ENDPOINT_MM, float)[:, None]
        return {
            "p1_endpoint_mm": (point[:, 0] + evaluate(solution, point).displacement_mm[0]).tolist()
        }
    nodes = apex_nodes(solution.space.mesh)
    u = solution.displacement_mm[-1]
    x = solution.space.nodes_mm
    return {
        f"p{problem}_apex_endo_z_mm": float(x[2, nodes["endo"]] + u[nodes["endo"], 2]),
        f"p{problem}_apex_epi_z_mm": float(x[2, nodes["epi"]] + u[nodes["epi"], 2]),
        f"p{problem}_cavity_volume_mm3": cavity_volume(solution, "endocardium"),
    }


def run(
    problem: int,
    level: float,
    options: Options | None = None,
    steps: int | None = None,
    final_load: float = 1.0,
) -> BenchmarkRun:
    """Build and solve one problem on one mesh level in ``steps`` equal load steps up to
    ``final_load`` (1: the benchmark's loads); the wall time includes meshing and fibres.
    ``options=None``: :data:`OPTIONS` with the problem's :data:`QUADRATURE`."""
    if problem not in PROBLEMS:
        raise InputError(None, "problem", f"must be one of {sorted(PROBLEMS)}, got {problem}")
    options = options or replace(OPTIONS, quadrature_order=QUADRATURE[problem])
    start = time.perf_counter()
    fe_problem = PROBLEMS[problem](level, options)
    steps = steps or STEPS[problem]
    solution = fe_problem.solve(np.linspace(final_load / steps, final_load, steps))
    values = reported(problem, solution)
    return BenchmarkRun(
        problem=problem,
        level=float(level),
        values=values,
        dofs=int(fe_problem.space.n),
        elements=int(fe_problem.space.n_elements),
        newton_iterations=len(solution.iterations),
        cutbacks=solution.cutbacks,
        wall_s=time.perf_counter() - start,
        solution=solution,
    )


def scalar_quantities(run_: BenchmarkRun) -> dict[str, float]:
    """The run's quantities as scalars (the endpoint split into x, y, z) for the
    refinement table."""
    out: dict[str, float] = {}
    for key, value in run_.values.items():
        if isinstance(value, list):
            out.update(
                {f"{key[:-3]}_{axis}_mm": float(v) for axis, v in zip("xyz", value, strict=True)}
            )
        else:
            out[key] = float(value)
    return out


def refinement_study(
    problem: int, levels: Sequence[float], options: Options | None = None
) -> list[BenchmarkRun]:
    """Solve ``problem`` on each mesh level (coarse to fine)."""
    return [run(problem, level, options) for level in levels]


#: mesh levels of the refinement study (coarse to fine); the last is the converged mesh. Problem 3's
#: endocardial apex converges slowest (the fibre field is singular there): 0.23 mm from ndiv 1 to
#: 1.5, 0.04 mm from 1.5 to 2. Problem 1 from h = 0.5 mm: at h = 1 the beam is meshed nearly as at
#: 0.5 (202 and 434 elements, one or two through the 1 mm thickness)
LEVELS = {1: (0.5, 0.25, 0.125), 2: (1.0, 1.5, 2.0), 3: (1.0, 1.5, 2.0)}
#: the study converges a length when the last refinement changed it by less than this
TOLERANCE_MM = 0.05
#: the columns of a study row that are not reported quantities (``peak_mb``: measured by
#: benchmarks/land2015.py)
RUN_COLUMNS = (
    "problem",
    "level",
    "dofs",
    "elements",
    "newton_iterations",
    "cutbacks",
    "wall_s",
    "peak_mb",
)


def study_row(run_: BenchmarkRun) -> dict[str, float]:
    """Problem, level, dofs, elements, iterations, cut-backs, wall time and the
    quantities of one run."""
    return {
        "problem": run_.problem,
        "level": run_.level,
        "dofs": run_.dofs,
        "elements": run_.elements,
        "newton_iterations": run_.newton_iterations,
        "cutbacks": run_.cutbacks,
        "wall_s": run_.wall_s,
        **scalar_quantities(run_),
    }


def quantities(row: dict[str, float]) -> dict[str, float]:
    """The reported quantities of a study row (its keys other than :data:`RUN_COLUMNS`)."""
    return {key: value for key, value in row.items() if key not in RUN_COLUMNS}


def _by_problem(rows: Sequence[dict[str, float]]) -> dict[int, list[dict[str, float]]]:
    """Rows grouped by problem, each group coarse to fine (by dofs)."""
    groups: dict[int, list[dict[str, float]]] = {}
    for row in rows:
        groups.setdefault(int(row["problem"]), []).append(row)
    return {
        problem: sorted(group, key=lambda r: r["dofs"]) for problem, group in sorted(groups.items())
    }


def reference_scalars() -> dict[str, float]:
    """:data:`REFERENCE` with the endpoint split into x and z (its y is not reported)."""
    out = {}
    for key, value in REFERENCE.items():
        if isinstance(value, tuple):
            out.update(
                {
                    f"{key[:-3]}_{axis}_mm": v
                    for axis, v in zip("xyz", value, strict=True)
                    if v is not None
                }
            )
        else:
            out[key] = value
    return out


def convergence(rows: Sequence[dict[str, float]]) -> dict[str, dict[str, float | bool | None]]:
    """Per quantity of one problem's study (rows coarse to fine): the change over the last
    refinement, whether it is within :data:`TOLERANCE_MM` (lengths; volumes relative to 0.05 mm over
    the cavity's size, i.e. ``3 * 0.05 / r`` with the converged volume's equivalent-sphere radius
    r), and the difference from :data:`REFERENCE`."""
    last, previous = quantities(rows[-1]), quantities(rows[-2])
    reference = reference_scalars()
    out = {}
    for key, value in last.items():
        change = value - previous[key]
        if key.endswith("_mm3"):
            radius = (3.0 * value / (4.0 * np.pi)) ** (1.0 / 3.0)
            converged = abs(change) / value <= 3.0 * TOLERANCE_MM / radius
        else:
            converged = abs(change) <= TOLERANCE_MM
        out[key] = {
            "value": value,
            "last_change": change,
            "converged": bool(converged),
            "reference": reference.get(key),
            "difference_from_reference": None if key not in reference else value - reference[key],
        }
    return out


def issue_values(row: dict[str, float]) -> Mapping[str, float | list[float]]:
    """The reported quantities of a study row (problem 1's endpoint as the list [x, y, z])."""
    values = quantities(row)
    if int(row["problem"]) == 1:
        return {"p1_endpoint_mm": [values[f"p1_endpoint_{axis}_mm"] for axis in "xyz"]}
    return values


def write_study(out_dir: Path, rows: Sequence[dict[str, float]]) -> tuple[Path, Path, Path]:
    """From the study rows (:func:`study_row`, any problems and levels): ``land2015.json`` (the
    reported quantities at each problem's finest mesh, dofs, study, convergence, references),
    ``land2015_convergence.csv`` (the table) and ``land2015_convergence.png`` (the figure)."""
    from cardiocal.io import Meta, atomic_path, write_json

    out_dir = Path(out_dir)
    groups = _by_problem(rows)
    payload: dict = {}
    for problem, group in groups.items():
        payload.update(issue_values(group[-1]))
        payload[f"p{problem}_dofs"] = int(group[-1]["dofs"])
    table = [row for group in groups.values() for row in group]
    payload.update(
        {
            "formulation": "exactly incompressible Taylor-Hood P2/P1 "
            "(Lagrange-multiplier pressure), curved 10-node tetrahedra",
            "tolerance_mm": TOLERANCE_MM,
            # a problem solved on a single level has no refinement to judge
            "convergence": {
                f"p{p}": convergence(group) for p, group in groups.items() if len(group) >= 2
            },
            "reference": REFERENCE,
            "reference_source": REFERENCE_SOURCE,
            "study": table,
        }
    )
    json_path = out_dir / "land2015.json"
    levels = {p: [r["level"] for r in group] for p, group in groups.items()}
    write_json(
        json_path,
        payload,
        Meta(params={"levels": levels, "steps": STEPS, "quadrature": QUADRATURE}),
    )
    csv_path = out_dir / "land2015_convergence.csv"
    present = set().union(*table)
    columns = [c for c in RUN_COLUMNS if c in present] + list(
        dict.fromkeys(key for row in table for key in quantities(row))
    )
    with atomic_path(csv_path) as tmp:
        lines = [",".join(columns)] + [
            ",".join("" if row.get(c) is None else f"{row[c]:.6g}" for c in columns)
            for row in table
        ]
        tmp.write_text("\n".join(lines) + "\n")
    png_path = out_dir / "land2015_convergence.png"
    plot_convergence(groups, png_path)
    return json_path, csv_path, png_path


def plot_convergence(groups: dict[int, list[dict[str, float]]], path: Path) -> None:
    """Each quantity's difference from :data:`REFERENCE` against the number of dofs: lengths in mm
    with the +-0.05 mm tolerance shaded, cavity volumes in per cent; one marker a mesh level."""
    from matplotlib.ticker import FuncFormatter, NullFormatter

    from cardiocal.plots.common import plt, save_figure

    reference = reference_scalars()
    figure, (lengths, volumes) = plt.subplots(1, 2, figsize=(13, 4.5))
    for group in groups.values():
        dofs = [r["dofs"] for r in group]
        for key in quantities(group[-1]):
            if key not in reference:
                continue
            values = np.array([r[key] for r in group])
            label = key.replace("_mm3", "").replace("_mm", "")
            if key.endswith("_mm3"):
                volumes.semilogx(dofs, 100.0 * (values / reference[key] - 1.0), "o-", label=label)
            else:
                lengths.semilogx(dofs, values - reference[key], "o-", label=label)
    lengths.axhspan(
        -TOLERANCE_MM, TOLERANCE_MM, color="0.9", zorder=0, label=f"+-{TOLERANCE_MM} mm"
    )
    lengths.set_ylabel("value - reference (mm)")
    volumes.set_ylabel("volume / reference - 1 (%)")
    for ax in (lengths, volumes):
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set_xlabel("degrees of freedom (one tick a mesh)")
        ax.set_xticks(
            sorted(
                {
                    float(x)
                    for line in ax.get_lines()
                    if line.get_marker() == "o"
                    for x in line.get_xdata()
                }
            )
        )
        ax.xaxis.set_major_formatter(FuncFormatter(lambda x, _: f"{x:,.0f}"))
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.tick_params(axis="x", labelrotation=30, labelsize=8)
        ax.legend(fontsize=8)
    lengths.set_title("lengths: problem 1 end point, problems 2-3 apex z", fontsize=10)
    volumes.set_title("cavity volumes, problems 2-3", fontsize=10)
    figure.suptitle(
        "Land et al. 2015 benchmark: refinement study against the "
        "Simula-FEniCS reference (axisymmetric P2, finest mesh)",
        fontsize=10,
    )
    save_figure(figure, path)
