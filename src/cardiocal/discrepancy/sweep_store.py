"""The store of one phantom sweep run (rule ``sweep_phantom``,
``results/discrepancy/sweep/case_<X>/<candidate>~<value>.h5``): the markers' trajectories of the FE
model with one candidate extension at one value, read back by the surrogate of
:func:`cardiocal.discrepancy.phantom.read_sweep`.

Layout (``meta.layout`` = :data:`LAYOUT`): attributes ``candidate`` ('baseline' or an FE
candidate's name) and ``value`` (in the candidate's unit); datasets ``time_s`` (steps + 1,) [s],
``marker_ids`` (markers,) [1], ``marker_reference_mm`` (markers, 3) [mm],
``marker_displacement_mm`` (steps + 1, markers, 3) [mm] and ``marker_displacement_gradient``
(steps + 1, markers, 3, 3) [1], du_i/dX_j.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cardiocal.io import (
    Meta,
    atomic_hdf5,
    open_hdf5,
    put_dataset,
    read_attribute,
    read_dataset,
)
from cardiocal.phantom.simulate import PhantomRun

#: the store and version of a sweep file, in its /meta
LAYOUT = "cardiocal.phantom_sweep_run/2"


@dataclass(frozen=True)
class SweepRun:
    """One swept FE run: the candidate ('baseline' for none), its value and the markers' run."""

    candidate: str
    value: float
    run: PhantomRun

    def write(self, path: str | Path, meta: Meta) -> None:
        """Write the run atomically (nothing is left behind if it fails)."""
        run = self.run
        with atomic_hdf5(path, meta, LAYOUT) as handle:
            handle.attrs["candidate"] = self.candidate
            handle.attrs["value"] = self.value
            put_dataset(handle, "time_s", run.time_s, "s")
            put_dataset(handle, "marker_ids", np.array(run.marker_ids), "1")
            put_dataset(handle, "marker_reference_mm", run.marker_reference_mm, "mm")
            put_dataset(handle, "marker_displacement_mm", run.marker_displacement_mm, "mm")
            put_dataset(
                handle,
                "marker_displacement_gradient",
                run.marker_displacement_gradient,
                "1",
                "(time, marker, i, j): du_i/dX_j",
            )

    @classmethod
    def read(cls, path: str | Path) -> SweepRun:
        """The run of ``path``, checked: its layout, every dataset's units, shapes that agree and
        finite values; one line naming the file and the field otherwise."""
        path = Path(path)
        with open_hdf5(path, LAYOUT) as handle:
            candidate = str(read_attribute(path, handle, "candidate"))
            value = float(read_attribute(path, handle, "value"))
            time_s = read_dataset(path, handle, "time_s", "s", (-1,))
            ids = read_dataset(path, handle, "marker_ids", "1", (-1,))
            steps, markers = time_s.size, ids.size
            run = PhantomRun(
                time_s,
                tuple(int(i) for i in ids),
                read_dataset(path, handle, "marker_reference_mm", "mm", (markers, 3)),
                read_dataset(path, handle, "marker_displacement_mm", "mm", (steps, markers, 3)),
                None,
                read_dataset(
                    path, handle, "marker_displacement_gradient", "1", (steps, markers, 3, 3)
                ),
            )
            return cls(candidate, value, run)
