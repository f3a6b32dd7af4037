"""HDF5 layout of one case's tagged-MRI sector strains (``results/strain/case_<X>.h5``) and its
validating reader.

    /time_s                                   frame times of the tagged series (s)
    /displacement_mm                          (frames, rows, cols, 2) the registration's in-plane
                                              displacement
    /bsdir/<sector>/{Err, Ezz, Erz}           sector means of the registration's Green strain
                                              (frames,)
    /fe/<sector>/{Err, Ezz, Erz}              the same sector means of the FE run's Green strain
                                              (frames,)
    /sectors/<sector>/reference_points_mm     (3, n) phantom coordinates of the sector's reference
                                              pixel centres
    /registration_error/draw_<k>/<sector>/{Err, Ezz, Erz}
                                              optional: draw k = 0, 1, ... of the registration's
                                              error estimated on the FE run's motion imaged like
                                              the series (:mod:`cardiocal.imaging.
                                              registration_error`; frames,)
    /meta                                     provenance (cardiocal.io.Meta) and
                                              ``layout`` = :data:`LAYOUT`

Frame 0 is the registration's reference: its strain is zero by construction.

The comparison of the two (``results/compare/strain_case_<X>.json``,
:func:`cardiocal.imaging.bsdir.compare_sector_strains`) is written and read here too:

    rmse          {sector: {Err, Ezz, Erz}}  RMSE of BSDIR - FE over the frames
    peak_strain   {sector: {component: {"bsdir", "fe"}}}  the largest-magnitude value of each
    meta          provenance and ``layout`` = :data:`COMPARISON_LAYOUT`
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from cardiocal.errors import InputError
from cardiocal.imaging.bsdir import COMPONENTS
from cardiocal.io import Meta, atomic_hdf5, open_hdf5, put_dataset
from cardiocal.io.json_store import JsonStore

#: the store and version written to /meta (checked by the reader)
LAYOUT = "cardiocal.sector_strains/2"
COMPARISON_LAYOUT = "cardiocal.strain_comparison/2"

_BY_COMPONENT = {"type": "object", "required": list(COMPONENTS)}
#: the strain comparison's keys (module docstring)
COMPARISON_SCHEMA: dict[str, Any] = {
    "type": "object",
    "required": ["rmse", "peak_strain"],
    "properties": {
        "rmse": {
            "type": "object",
            "minProperties": 1,
            "additionalProperties": {
                **_BY_COMPONENT,
                "additionalProperties": {"type": "number", "minimum": 0},
            },
        },
        "peak_strain": {
            "type": "object",
            "minProperties": 1,
            "additionalProperties": {
                **_BY_COMPONENT,
                "additionalProperties": {
                    "type": "object",
                    "required": ["bsdir", "fe"],
                    "additionalProperties": {"type": "number"},
                },
            },
        },
    },
}


_COMPARISON = JsonStore(
    "strain comparison", COMPARISON_LAYOUT, COMPARISON_SCHEMA, finite=("rmse", "peak_strain")
)
#: write one case's BSDIR-against-FE comparison (refused if it breaks :data:`COMPARISON_SCHEMA`)
write_strain_comparison = _COMPARISON.write
#: one case's comparison, checked (layout, finite numbers, schema)
read_strain_comparison = _COMPARISON.read


@dataclass(frozen=True)
class SectorStrains:
    """One case's sector strains: the registration's, the FE run's, and the sectors'
    material points."""

    time_s: np.ndarray
    #: sector -> component (:data:`cardiocal.imaging.bsdir.COMPONENTS`) -> (frames,)
    bsdir: dict[str, dict[str, np.ndarray]]
    fe: dict[str, dict[str, np.ndarray]]
    #: sector -> (3, n) reference pixel centres (mm)
    reference_points_mm: dict[str, np.ndarray]
    #: (frames, rows, cols, 2) or None when read without it
    displacement_mm: np.ndarray | None = None
    #: per noise draw, sector -> component -> (frames,): the registration's estimated error
    #: (None: not estimated)
    registration_error: list[dict[str, dict[str, np.ndarray]]] | None = None

    def write(self, path: str | Path, meta: Meta) -> None:
        """Write atomically (layout in the module docstring)."""
        with atomic_hdf5(path, meta, LAYOUT) as handle:
            put_dataset(handle, "time_s", self.time_s, "s")
            if self.displacement_mm is not None:
                handle.create_dataset(
                    "displacement_mm",
                    data=self.displacement_mm.astype("float32"),
                    compression="gzip",
                ).attrs["units"] = "mm"
            for sector, components in self.bsdir.items():
                for component in COMPONENTS:
                    put_dataset(handle, f"bsdir/{sector}/{component}", components[component], "1")
                    put_dataset(handle, f"fe/{sector}/{component}", self.fe[sector][component], "1")
                    for k, draw in enumerate(self.registration_error or []):
                        put_dataset(
                            handle,
                            f"registration_error/draw_{k}/{sector}/{component}",
                            draw[sector][component],
                            "1",
                        )
                put_dataset(
                    handle,
                    f"sectors/{sector}/reference_points_mm",
                    self.reference_points_mm[sector],
                    "mm",
                    "phantom coordinates (3, n) of the sector's reference pixel centres",
                )

    @classmethod
    def read(cls, path: str | Path) -> SectorStrains:
        """Read and check every dataset (present, finite, one value a frame; increasing frame
        times); without the registration's displacement field."""
        path = Path(path)
        with open_hdf5(path, LAYOUT) as handle:
            return cls._read(path, handle)

    @classmethod
    def _read(cls, path: Path, handle: h5py.File) -> SectorStrains:
        for name in ("time_s", "bsdir", "fe", "sectors"):
            if name not in handle:
                raise InputError(
                    path,
                    name,
                    "missing (a strain file of an older version: rerun rule bsdir_strain)",
                )
        time_s = _finite(path, handle, "time_s", 1)
        if time_s.size < 2 or np.any(np.diff(time_s) <= 0):
            raise InputError(path, "time_s", "frame times must increase, at least two frames")
        if not len(handle["bsdir"]):
            raise InputError(path, "bsdir", "no sector")
        strains: dict[str, dict[str, dict[str, np.ndarray]]] = {"bsdir": {}, "fe": {}}
        draws = [
            f"registration_error/draw_{k}" for k in range(len(handle.get("registration_error", {})))
        ]
        strains |= {draw: {} for draw in draws}
        points = {}
        for sector in handle["bsdir"]:
            for source in strains:
                strains[source][sector] = {}
                for component in COMPONENTS:
                    values = _finite(path, handle, f"{source}/{sector}/{component}", 1)
                    if values.shape != time_s.shape:
                        raise InputError(
                            path,
                            f"{source}/{sector}/{component}",
                            f"{values.size} values for {time_s.size} frames",
                        )
                    strains[source][sector][component] = values
            points[sector] = _finite(path, handle, f"sectors/{sector}/reference_points_mm", 2)
            if points[sector].shape[0] != 3 or points[sector].shape[1] == 0:
                raise InputError(
                    path,
                    f"sectors/{sector}/reference_points_mm",
                    f"shape {points[sector].shape}, expected (3, n) with n >= 1",
                )
        return cls(
            time_s,
            strains["bsdir"],
            strains["fe"],
            points,
            registration_error=[strains[draw] for draw in draws] or None,
        )


def _finite(path: Path, handle: h5py.File, name: str, ndim: int) -> np.ndarray:
    if name not in handle:
        raise InputError(path, name, "missing dataset")
    values = np.asarray(handle[name][()], dtype=float)
    if values.ndim != ndim:
        raise InputError(path, name, f"{values.ndim} dimensions, expected {ndim}")
    if not np.all(np.isfinite(values)):
        raise InputError(path, name, "contains NaN or infinite values")
    return values
