"""Reading ``results/fe/case_<X>.h5`` back: the simulated run and the comparison record."""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np

from cardiocal.errors import InputError
from cardiocal.phantom.simulate import PhantomRun

REQUIRED = ("time_s", "markers/ids", "markers/reference_mm", "markers/displacement_mm")


def read_phantom_run(path: str | Path) -> PhantomRun:
    """The marker trajectories of a simulated case (no FE solution object)."""
    path = Path(path)
    if not path.is_file():
        raise InputError(path, None, "file not found")
    with h5py.File(path, "r") as handle:
        for name in REQUIRED:
            if name not in handle:
                raise InputError(path, name, "missing dataset")
        time_s = handle["time_s"][()]
        ids = tuple(int(i) for i in handle["markers/ids"][()])
        reference = handle["markers/reference_mm"][()]
        displacement = handle["markers/displacement_mm"][()]
    if displacement.shape != (time_s.size, len(ids), 3):
        raise InputError(
            path,
            "markers/displacement_mm",
            f"shape {displacement.shape}, expected {(time_s.size, len(ids), 3)}",
        )
    return PhantomRun(time_s, ids, reference, displacement, solution=None)


def volume_change_range(
    path: str | Path, cavities: tuple[str, ...] = ("lv", "rv")
) -> dict[str, dict[str, float]]:
    """Min and max over the cycle of each cavity's volume change (%, Zhu 2014 eq. 13)."""
    with h5py.File(path, "r") as handle:
        return {
            c: {
                "min": float(np.min(handle[f"cavities/{c}_change_percent"])),
                "max": float(np.max(handle[f"cavities/{c}_change_percent"])),
            }
            for c in cavities
            if f"cavities/{c}_change_percent" in handle
        }


def read_solution(mesh, path: str | Path, shear_modulus_kpa: float):
    """The stored converged states as a :class:`cardiocal.fe.Solution` on ``mesh`` (every step,
    the reference state first), for post-processing such as strains on an image slice."""
    from cardiocal.fe import NeoHookean, Solution
    from cardiocal.fe.assembly import MixedSpace

    with h5py.File(path, "r") as handle:
        if "solution" not in handle:
            raise InputError(path, "solution", "missing group (rerun simulate_phantom)")
        time_s = handle["solution/time_s"][()]
        displacement = handle["solution/displacement_mm"][()]
        pressure = handle["solution/pressure_kpa"][()]
    space = MixedSpace(mesh)
    if displacement.shape[1] != space.n_nodes:
        raise InputError(
            path,
            "solution/displacement_mm",
            f"{displacement.shape[1]} nodes, the mesh has {space.n_nodes}",
        )
    return Solution(
        space,
        NeoHookean(shear_modulus_kpa),
        None,
        time_s,
        displacement,
        pressure,
        np.zeros_like(displacement),
    )
