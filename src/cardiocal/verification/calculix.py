"""Independent check against CalculiX (``ccx``, ABAQUS-style input), as the paper did with ABAQUS.

The same 10-node mesh and nodal boundary values (and face springs: :func:`write_states_deck`) are
written as a CalculiX deck: C3D10 elements (CalculiX 2.20 has no hybrid tetrahedra),
``*HYPERELASTIC, NEO HOOKE`` with ``C10 = mu/2`` and ``D1 = 2/K`` for a bulk modulus ``K`` (default
1000 mu: nearly incompressible, its error then about 0.06 % in force), geometric nonlinearity, fixed
increments. The prescribed nodal displacements are ramped linearly within the step (CalculiX's
default amplitude); the final state of a hyperelastic body does not depend on the path. C3D10 uses
the node order of scikit-fem's P2 tetrahedron (corners, then edges 12, 23, 31, 14, 24, 34); elements
with negative orientation are renumbered. Units: mm, kPa, mN.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TypeVar

import numpy as np

from cardiocal.errors import CardiocalError
from cardiocal.fe.boundary import Spring
from cardiocal.fe.solver import Problem, _spring_matrix, boundary_facets

T = TypeVar("T")

# swap corners 0 and 1 (and the edges that follow them) to flip an element's orientation
_FLIP = np.array([1, 0, 2, 3, 4, 6, 5, 8, 7, 9])


@dataclass(frozen=True)
class CalculixResult:
    """CalculiX's nodal displacements and the nodal reaction forces on the requested face."""

    displacement_mm: np.ndarray  # (n_nodes, 3), in the solver's node order
    reaction_nodes: np.ndarray  # node indices of the reaction face
    reaction_mn: np.ndarray  # (n, 3) nodal reaction forces on that face
    wall_s: float


def _nodes_and_elements(problem: Problem) -> tuple[list[str], list[str], np.ndarray]:
    """The deck's ``*NODE`` lines (set NALL), its C3D10 ``*ELEMENT`` lines (set EALL, every element
    positively oriented) and the nodes' reference positions (n_nodes, 3)."""
    X = problem.space.nodes_mm.T
    cells = problem.space.element_nodes.copy()
    a, b, c, d = (X[cells[:, k]] for k in range(4))
    negative = np.einsum("ei,ei->e", np.cross(b - a, c - a), d - a) < 0
    cells[negative] = cells[negative][:, _FLIP]
    nodes = ["*NODE, NSET=NALL"] + [
        f"{i + 1}, {x:.12e}, {y:.12e}, {z:.12e}" for i, (x, y, z) in enumerate(X)
    ]
    elements = ["*ELEMENT, TYPE=C3D10, ELSET=EALL"] + [
        f"{e + 1}, " + ", ".join(str(n + 1) for n in row) for e, row in enumerate(cells)
    ]
    return nodes, elements, X


def _material(mu_kpa: float, bulk_modulus_kpa: float) -> list[str]:
    """The neo-Hookean material and the solid section of every element."""
    return [
        "*MATERIAL, NAME=NEOHOOKE",
        "*HYPERELASTIC, NEO HOOKE",
        f"{mu_kpa / 2.0:.12e}, {2.0 / bulk_modulus_kpa:.12e}",
        "*SOLID SECTION, ELSET=EALL, MATERIAL=NEOHOOKE",
    ]


def write_deck(
    path: Path,
    problem: Problem,
    load: float,
    mu_kpa: float,
    bulk_modulus_kpa: float,
    increments: int,
    reaction_boundary: str,
) -> np.ndarray:
    """Write ``path`` (a CalculiX .inp); return the node indices of ``reaction_boundary``."""
    space = problem.space
    prescribed = problem.dirichlet_values(load)
    dofs = problem.dirichlet_dofs
    face_nodes = space.ubasis.get_dofs(problem.space.mesh.boundaries[reaction_boundary]).all()
    nodes, elements, _ = _nodes_and_elements(problem)
    lines = [
        "*HEADING",
        "cardiocal: same mesh and boundary values as the cardiocal solver",
        *nodes,
        *elements,
    ]
    lines.append("*NSET, NSET=REACTION")
    lines += [
        ", ".join(str(n + 1) for n in face_nodes[i : i + 16]) for i in range(0, face_nodes.size, 16)
    ]
    lines += _material(mu_kpa, bulk_modulus_kpa)
    lines += [
        f"*STEP, NLGEOM, INC={10 * increments}",
        "*STATIC, DIRECT",
        f"{1.0 / increments:.12e}, 1.0",
        "*BOUNDARY",
    ]
    lines += [
        f"{dof // 3 + 1}, {dof % 3 + 1}, {dof % 3 + 1}, {value:.12e}"
        for dof, value in zip(dofs, prescribed, strict=True)
    ]
    lines += ["*NODE PRINT, NSET=NALL", "U", "*NODE PRINT, NSET=REACTION", "RF", "*END STEP", ""]
    path.write_text("\n".join(lines))
    return face_nodes


def run_calculix(
    problem: Problem,
    load: float,
    mu_kpa: float,
    reaction_boundary: str,
    bulk_modulus_kpa: float | None = None,
    increments: int = 10,
    threads: int | None = None,
) -> CalculixResult:
    """Solve the problem's boundary values at ``load`` with CalculiX; raise if ccx fails
    or is missing."""
    kappa = 1000.0 * mu_kpa if bulk_modulus_kpa is None else bulk_modulus_kpa
    face_nodes, text, wall = _run_ccx(
        lambda deck: write_deck(deck, problem, load, mu_kpa, kappa, increments, reaction_boundary),
        threads,
    )
    n_nodes = problem.space.n_nodes
    u = _last_block(text, "displacements", n_nodes)
    rf_all = _last_block(text, "forces", n_nodes)
    return CalculixResult(u, face_nodes, rf_all[face_nodes], wall)


def _run_ccx(write: Callable[[Path], T], threads: int | None) -> tuple[T, str, float]:
    """Write a deck with ``write(path)`` in a temporary folder and run ccx on it with ``threads``
    (default: every core); (what ``write`` returned, the .dat text, ccx's wall seconds). Raises if
    ccx is missing, fails or does not converge."""
    ccx = shutil.which("ccx")
    if ccx is None:
        raise CardiocalError(
            "calculix: the ccx executable is not on PATH (Debian package calculix-ccx)"
        )
    workers = str(threads or os.cpu_count() or 1)
    with tempfile.TemporaryDirectory(prefix="cardiocal-ccx-") as tmp:
        written = write(Path(tmp) / "job.inp")
        start = time.perf_counter()
        run = subprocess.run(
            [ccx, "-i", "job"],
            cwd=tmp,
            env=dict(os.environ, OMP_NUM_THREADS=workers, CCX_NPROC_EQUATION_SOLVER=workers),
            capture_output=True,
            text=True,
        )
        wall = time.perf_counter() - start
        dat = Path(tmp) / "job.dat"
        if run.returncode != 0 or not dat.exists() or "*ERROR" in run.stdout:
            tail = " | ".join(line.strip() for line in run.stdout.splitlines()[-5:])
            raise CardiocalError(f"calculix: ccx failed (exit {run.returncode}): {tail}")
        text = dat.read_text()
    if "job did not converge" in text.lower():
        raise CardiocalError("calculix: ccx did not converge")
    return written, text, wall


def _last_block(text: str, name: str, n_nodes: int) -> np.ndarray:
    """The last ``name (...) for set ... and time ...`` table of a .dat file as an
    (n_nodes, 3) array."""
    blocks = _blocks(text, name, n_nodes, r"\w+")
    if not blocks:
        raise CardiocalError(f"calculix: no '{name}' table in the .dat output")
    return blocks[-1][1]


@dataclass(frozen=True)
class CalculixStates:
    """CalculiX's nodal displacements at a sequence of loads (one ``*STEP`` each, from
    the previous)."""

    loads: np.ndarray  # (n_loads,)
    displacement_mm: np.ndarray  # (n_loads, n_nodes, 3), in the solver's node order
    wall_s: float


def spring_node_weights_mm2(problem: Problem, spring: Spring) -> tuple[np.ndarray, np.ndarray]:
    """(nodes, weights in mm^2) of a face spring lumped to its P2 nodes by diagonal scaling
    (Hinton, Rock & Zienkiewicz 1976): w_i = M_ii A / sum_j M_jj with M the face's consistent
    mass matrix and A its area, so that the weights are positive at the corners and the midsides
    (row sums of a quadratic triangle's matrix vanish at its corners) and add up to the area.
    CalculiX has no consistent face spring; the lumped one is an independent discretisation of the
    same Robin condition."""
    facets = boundary_facets(problem.space.mesh, spring.boundary)
    matrix = _spring_matrix(problem.space.mesh, facets, Spring(spring.boundary, 1.0))[0::3, 0::3]
    nodes = problem.space.ubasis.get_dofs(facets).all()
    diagonal = matrix.diagonal()[nodes]
    return nodes, diagonal * matrix.sum() / diagonal.sum()


def write_states_deck(
    path: Path,
    problem: Problem,
    loads: np.ndarray,
    mu_kpa: float,
    bulk_modulus_kpa: float,
    increments: int,
) -> None:
    """Write ``path`` (a CalculiX .inp): the problem's mesh and neo-Hookean material (module
    docstring), its Dirichlet values and its face springs (:class:`cardiocal.fe.boundary.Spring`,
    isotropic, lumped: :func:`spring_node_weights_mm2`), one ``*STEP`` a load. A spring with a
    moving anchor ties each face node to an anchor node of the same position by SPRING2 elements
    (one a direction), the anchors' displacement prescribed at every load; one at rest, SPRING1
    elements to ground."""
    space = problem.space
    nodes_lines, elements_lines, X = _nodes_and_elements(problem)
    n_nodes = X.shape[0]
    lines = [
        "*HEADING",
        "cardiocal: same mesh and boundary conditions as the cardiocal solver",
        *nodes_lines,
    ]
    springs = [bc for bc in problem.bcs if isinstance(bc, Spring)]
    lumped = [
        spring_node_weights_mm2(problem, spring) for spring in springs
    ]  # (nodes, weights) a spring
    anchors = []  # (spring, its nodes, their anchor node numbers)
    next_node = n_nodes + 1
    for spring, (nodes, _) in zip(springs, lumped, strict=True):
        if spring.tangential != spring.normal_stiffness_kpa_per_mm:
            raise CardiocalError(
                f"calculix: Spring({spring.boundary}) is not isotropic; only k_n = k_t is written"
            )
        if spring.anchor is not None:
            numbers = np.arange(next_node, next_node + nodes.size)
            next_node += nodes.size
            anchors.append((spring, nodes, numbers))
            lines.append("*NODE, NSET=NANCHOR")
            lines += [
                f"{m}, {x:.12e}, {y:.12e}, {z:.12e}"
                for m, (x, y, z) in zip(numbers, X[nodes], strict=True)
            ]
    lines += elements_lines
    element = len(elements_lines)
    for s, (spring, (nodes, weights)) in enumerate(zip(springs, lumped, strict=True)):
        partner = next((numbers for bc, _, numbers in anchors if bc is spring), None)
        for i, (node, weight) in enumerate(zip(nodes, weights, strict=True)):
            for dof in (1, 2, 3):
                name = f"S{s}N{node + 1}D{dof}"
                kind, connect, dofs = (
                    ("SPRING1", f"{node + 1}", f"{dof}")
                    if partner is None
                    else ("SPRING2", f"{node + 1}, {partner[i]}", f"{dof}, {dof}")
                )
                # a stiffness always with an exponent: a bare integer would read as a dof
                lines += [
                    f"*ELEMENT, TYPE={kind}, ELSET={name}",
                    f"{element}, {connect}",
                    f"*SPRING, ELSET={name}",
                    dofs,
                    f"{spring.normal_stiffness_kpa_per_mm * weight:.12e}",
                ]
                element += 1
    lines += _material(mu_kpa, bulk_modulus_kpa)
    for load in np.asarray(loads, dtype=float):
        lines += [
            f"*STEP, NLGEOM, INC={100 * increments}",
            "*STATIC",
            f"{1.0 / increments:.12e}, 1.0, {1e-3 / increments:.12e}, {1.0 / increments:.12e}",
            "*BOUNDARY",
        ]
        lines += [
            f"{dof // 3 + 1}, {dof % 3 + 1}, {dof % 3 + 1}, {value:.12e}"
            for dof, value in zip(
                problem.dirichlet_dofs, problem.dirichlet_values(load), strict=True
            )
        ]
        for spring, nodes, numbers in anchors:
            g = spring.anchor_displacement(space.nodes_mm[:, nodes], float(load))
            lines += [
                f"{m}, {k + 1}, {k + 1}, {g[k, i]:.12e}"
                for i, m in enumerate(numbers)
                for k in range(3)
            ]
        lines += ["*NODE PRINT, NSET=NALL, FREQUENCY=100000", "U", "*END STEP"]
    path.write_text("\n".join(lines) + "\n")


def run_calculix_states(
    problem: Problem,
    loads,
    mu_kpa: float,
    bulk_modulus_kpa: float | None = None,
    increments: int = 5,
    threads: int | None = None,
) -> CalculixStates:
    """Solve the problem at every load of ``loads`` in turn with CalculiX
    (:func:`write_states_deck`); raise if ccx is missing, fails or does not converge."""
    loads = np.asarray(loads, dtype=float)
    kappa = 1000.0 * mu_kpa if bulk_modulus_kpa is None else bulk_modulus_kpa
    _, text, wall = _run_ccx(
        lambda deck: write_states_deck(deck, problem, loads, mu_kpa, kappa, increments), threads
    )
    n_nodes = problem.space.n_nodes
    blocks = _blocks(text, "displacements", n_nodes)
    at_step_ends = [
        next((u for time_s, u in blocks if abs(time_s - (k + 1)) < 1e-6), None)
        for k in range(loads.size)
    ]
    if any(u is None for u in at_step_ends):
        raise CardiocalError(
            "calculix: the .dat output lacks the displacements at the end of "
            f"step {1 + [u is None for u in at_step_ends].index(True)}"
        )
    displacement = np.stack(at_step_ends)  # type: ignore[arg-type]  # Nones excluded just above
    if not np.all(np.isfinite(displacement)):
        raise CardiocalError("calculix: the .dat output lacks the displacements of some nodes")
    return CalculixStates(loads, displacement, wall)


def _blocks(
    text: str, name: str, n_nodes: int, node_set: str = "NALL"
) -> list[tuple[float, np.ndarray]]:
    """Every ``name (...) for set <node_set> and time t`` table of a .dat file (``node_set`` a
    regular expression): (t, (n_nodes, 3)), NaN for the nodes it lacks, the total time t counting
    one a step; rows of nodes beyond ``n_nodes`` (anchors) are left out."""
    out = []
    for match in re.finditer(
        rf"^\s*{name} \(\w+,\w+,\w+\) for set {node_set} and time\s+(\S+)\s*$", text, flags=re.M
    ):
        values = np.full((n_nodes, 3), np.nan)
        for line in text[match.end() :].splitlines():
            parts = line.split()
            if not parts:
                continue
            if len(parts) != 4 or not parts[0].isdigit():
                break
            node = int(parts[0])
            if node <= n_nodes:
                values[node - 1] = [float(v) for v in parts[1:]]
        out.append((float(match.group(1)), values))
    return out
