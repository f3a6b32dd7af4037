"""Independent check against CalculiX (``ccx``, ABAQUS-style input), as the paper did with ABAQUS.

The same 10-node mesh and nodal boundary values are written as a CalculiX deck: C3D10 elements
(CalculiX 2.20 has no hybrid tetrahedra), ``*HYPERELASTIC, NEO HOOKE`` with ``C10 = mu/2`` and
``D1 = 2/K`` for a bulk modulus ``K`` (default 1000 mu: nearly incompressible, its error then
about 0.06 % in force), geometric nonlinearity, fixed increments. The prescribed nodal
displacements are ramped linearly within the step (CalculiX's default amplitude); the final
state of a hyperelastic body does not depend on the path. C3D10 uses the node order of
scikit-fem's P2 tetrahedron (corners, then edges 12, 23, 31, 14, 24, 34); elements with negative
orientation are renumbered. Units: mm, kPa, mN.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cardiocal.errors import CardiocalError
from cardiocal.fe.solver import Problem

# swap corners 0 and 1 (and the edges that follow them) to flip an element's orientation
_FLIP = np.array([1, 0, 2, 3, 4, 6, 5, 8, 7, 9])


@dataclass(frozen=True)
class CalculixResult:
    """CalculiX's nodal displacements and the nodal reaction forces on the requested face."""

    displacement_mm: np.ndarray  # (n_nodes, 3), in the solver's node order
    reaction_nodes: np.ndarray  # node indices of the reaction face
    reaction_mn: np.ndarray  # (n, 3) nodal reaction forces on that face
    wall_s: float


def write_deck(path: Path, problem: Problem, load: float, mu_kpa: float, bulk_modulus_kpa: float, increments: int, reaction_boundary: str) -> np.ndarray:
    """Write ``path`` (a CalculiX .inp); return the node indices of ``reaction_boundary``."""
    space = problem.space
    X = space.nodes_mm.T
    cells = space.element_nodes.copy()
    a, b, c, d = (X[cells[:, k]] for k in range(4))
    negative = np.einsum("ei,ei->e", np.cross(b - a, c - a), d - a) < 0
    cells[negative] = cells[negative][:, _FLIP]
    prescribed = problem.dirichlet_values(load)
    dofs = problem.dirichlet_dofs
    face_nodes = space.ubasis.get_dofs(problem.space.mesh.boundaries[reaction_boundary]).all()
    lines = ["*HEADING", "cardiocal: same mesh and boundary values as the cardiocal solver", "*NODE, NSET=NALL"]
    lines += [f"{i + 1}, {x:.12e}, {y:.12e}, {z:.12e}" for i, (x, y, z) in enumerate(X)]
    lines.append("*ELEMENT, TYPE=C3D10, ELSET=EALL")
    lines += [f"{e + 1}, " + ", ".join(str(n + 1) for n in row) for e, row in enumerate(cells)]
    lines.append("*NSET, NSET=REACTION")
    lines += [", ".join(str(n + 1) for n in face_nodes[i : i + 16]) for i in range(0, face_nodes.size, 16)]
    lines += [
        "*MATERIAL, NAME=NEOHOOKE",
        "*HYPERELASTIC, NEO HOOKE",
        f"{mu_kpa / 2.0:.12e}, {2.0 / bulk_modulus_kpa:.12e}",
        "*SOLID SECTION, ELSET=EALL, MATERIAL=NEOHOOKE",
        f"*STEP, NLGEOM, INC={10 * increments}",
        "*STATIC, DIRECT",
        f"{1.0 / increments:.12e}, 1.0",
        "*BOUNDARY",
    ]
    lines += [f"{dof // 3 + 1}, {dof % 3 + 1}, {dof % 3 + 1}, {value:.12e}" for dof, value in zip(dofs, prescribed)]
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
    """Solve the problem's boundary values at ``load`` with CalculiX; raise if ccx fails or is missing."""
    ccx = shutil.which("ccx")
    if ccx is None:
        raise CardiocalError("calculix: the ccx executable is not on PATH (Debian package calculix-ccx)")
    kappa = 1000.0 * mu_kpa if bulk_modulus_kpa is None else bulk_modulus_kpa
    with tempfile.TemporaryDirectory(prefix="cardiocal-ccx-") as tmp:
        deck = Path(tmp) / "job.inp"
        face_nodes = write_deck(deck, problem, load, mu_kpa, kappa, increments, reaction_boundary)
        env = dict(os.environ, OMP_NUM_THREADS=str(threads or os.cpu_count() or 1), CCX_NPROC_EQUATION_SOLVER=str(threads or os.cpu_count() or 1))
        start = time.perf_counter()
        run = subprocess.run([ccx, "-i", "job"], cwd=tmp, env=env, capture_output=True, text=True)
        wall = time.perf_counter() - start
        dat = Path(tmp) / "job.dat"
        if run.returncode != 0 or not dat.exists() or "*ERROR" in run.stdout:
            tail = " | ".join(line.strip() for line in run.stdout.splitlines()[-5:])
            raise CardiocalError(f"calculix: ccx failed (exit {run.returncode}): {tail}")
        text = dat.read_text()
    n_nodes = problem.space.n_nodes
    u = _last_block(text, "displacements", n_nodes)
    rf_all = _last_block(text, "forces", n_nodes)
    if "job did not converge" in text.lower():
        raise CardiocalError("calculix: ccx did not converge")
    return CalculixResult(u, face_nodes, rf_all[face_nodes], wall)


def _last_block(text: str, name: str, n_nodes: int) -> np.ndarray:
    """The last ``name (...) for set ... and time ...`` table of a .dat file as an (n_nodes, 3) array."""
    headers = [m.end() for m in re.finditer(rf"^\s*{name} \(\w+,\w+,\w+\) for set \w+ and time\s+\S+\s*$", text, flags=re.M)]
    if not headers:
        raise CardiocalError(f"calculix: no '{name}' table in the .dat output")
    values = np.full((n_nodes, 3), np.nan)
    for line in text[headers[-1] :].splitlines():
        parts = line.split()
        if not parts:
            continue
        if len(parts) != 4 or not parts[0].isdigit():
            break
        values[int(parts[0]) - 1] = [float(v) for v in parts[1:]]
    return values
