"""HDF5 layout of the phantom discrepancy's FE model (``results/discrepancy/phantom_fe_runs.h5``):
every FE run it solved, at the markers, with its exact tangent-linear sensitivity, and the
validating reader that gives back the model the stage fitted
(:class:`cardiocal.discrepancy.phantom.CaseTrajectories`).

    /case_<X>/time_s                 (n_steps,) s, the discrepancy's FE steps
    /case_<X>/marker_ids             (n_markers,)
    /case_<X>/reference_mm           (n_markers, 3) the markers' reference positions
    /case_<X>/gradient               (n_steps, n_markers, 3, 3) baseline du_i/dX_j at the markers
    /case_<X>/baseline_mm            (n_steps, n_markers, 3) the baseline run
    /case_<X>/<candidate>/values     (n_runs,) the solved parameter values, in the parameter's units
    /case_<X>/<candidate>/displacement_mm  (n_runs, n_steps, n_markers, 3) U(theta_i)
    /case_<X>/<candidate>/slope      (n_runs, n_steps, n_markers, 3) dU/dtheta at theta_i, mm per
                                     unit of the parameter (cardiocal.fe.sensitivities; at
                                     base_compliance = 0, cardiocal.fe.flexibility_sensitivity / mu)
    with the tagged-MRI strains as a witness, also (attribute sector_names on /case_<X>):
    /case_<X>/baseline_strain        (n_steps, n_sectors, 3) the baseline's sector means of Err,
                                     Ezz, Erz
    /case_<X>/<candidate>/strain, /strain_slope   (n_runs, n_steps, n_sectors, 3) and their slopes
    /case_<X>/model_error/<source>/marker_mm  (n_steps, n_markers, 3) a shape of the baseline
                                     markers' model error, source "mesh" or "geometry" (optional:
                                     cardiocal.discrepancy.phantom_fe), and /strain (n_steps,
                                     n_sectors, 3) the same of the sector strains, with sectors;
                                     source "registration" has the strains' alone
    /meta                            provenance (cardiocal.io.Meta) and ``layout`` = :data:`LAYOUT`

Between a candidate's runs the stage's model is the cubic Hermite interpolant of the runs and their
slopes (:meth:`CaseTrajectories.at`), so the file holds the fitted model entire: a user can ask it
for the markers at any value, or read how strongly each marker responds to each parameter.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import h5py
import numpy as np

from cardiocal.discrepancy.candidates import Candidate
from cardiocal.discrepancy.phantom import CaseTrajectories
from cardiocal.errors import InputError
from cardiocal.io import Meta, atomic_hdf5, open_hdf5, put_dataset

#: the store and version written to /meta (checked by the reader)
LAYOUT = "cardiocal.phantom_fe_runs/2"


def write_fe_runs(
    path: str | Path,
    trajectories: Mapping[str, CaseTrajectories],
    candidates: Mapping[str, Candidate],
    meta: Meta,
) -> None:
    """Write every case's runs and slopes atomically (layout in the module docstring)."""
    with atomic_hdf5(path, meta, LAYOUT) as handle:
        for case, model in sorted(trajectories.items()):
            if model.slope_mm is None:
                raise ValueError(
                    f"case {case}: a sweep has no slopes; only the FE model's runs are stored"
                )
            group = handle.create_group(f"case_{case}")
            put_dataset(group, "time_s", model.time_s, "s")
            put_dataset(group, "marker_ids", np.array(model.marker_ids), "1")
            put_dataset(group, "reference_mm", model.reference_mm, "mm")
            put_dataset(
                group, "gradient", model.gradient, "1", "(step, marker, i, j): baseline du_i/dX_j"
            )
            put_dataset(
                group, "baseline_mm", model.at(None, 0.0), "mm", "(step, marker, [u, v, w])"
            )
            for name, values in model.values.items():
                units = candidates[name].parameters[0].units
                runs = group.create_group(name)
                put_dataset(
                    runs,
                    "values",
                    values,
                    units,
                    f"solved values of {candidates[name].parameters[0].name}",
                )
                put_dataset(
                    runs,
                    "displacement_mm",
                    model.displacement_mm[name],
                    "mm",
                    "(run, step, marker, [u, v, w])",
                )
                put_dataset(
                    runs,
                    "slope",
                    model.slope_mm[name],
                    f"mm/({units})" if units != "1" else "mm",
                    "dU/dtheta at each run: exact tangent-linear sensitivity",
                )
                if model.strain is not None:
                    assert model.strain_slope is not None
                    put_dataset(
                        runs,
                        "strain",
                        model.strain[name],
                        "1",
                        "(run, step, sector, [Err, Ezz, Erz]) sector-mean Green strain",
                    )
                    put_dataset(
                        runs,
                        "strain_slope",
                        model.strain_slope[name],
                        f"1/({units})" if units != "1" else "1",
                        "dE/dtheta at each run",
                    )
            if model.strain is not None:
                group.attrs["sector_names"] = list(model.sector_names)
                put_dataset(
                    group,
                    "baseline_strain",
                    model.strain_at(None, 0.0),
                    "1",
                    "(step, sector, [Err, Ezz, Erz])",
                )
            for source in dict.fromkeys([*model.model_error_mm, *model.strain_model_error]):
                errors = group.require_group("model_error").create_group(source)
                if source in model.model_error_mm:
                    put_dataset(
                        errors,
                        "marker_mm",
                        model.model_error_mm[source],
                        "mm",
                        f"(step, marker, [u, v, w]) {source} error",
                    )
                if source in model.strain_model_error:
                    put_dataset(
                        errors,
                        "strain",
                        model.strain_model_error[source],
                        "1",
                        f"(step, sector, [Err, Ezz, Erz]) {source} error",
                    )


def _dataset(
    path: Path, group: h5py.Group, where: str, name: str, shape: tuple[int | None, ...]
) -> np.ndarray:
    field = f"{where}/{name}"
    if name not in group:
        raise InputError(path, field, "missing dataset")
    data = group[name][()]
    if data.ndim != len(shape) or any(
        want is not None and got != want for got, want in zip(data.shape, shape, strict=True)
    ):
        raise InputError(
            path,
            field,
            f"shape {data.shape}, expected {tuple('n' if s is None else s for s in shape)}",
        )
    if not np.all(np.isfinite(data)):
        raise InputError(path, field, "contains NaN or infinite values")
    return data


def read_fe_runs(path: str | Path) -> dict[str, CaseTrajectories]:
    """{case: the stage's FE model of the case}, every dataset's presence, shape and
    values checked."""
    path = Path(path)
    handle = open_hdf5(path, LAYOUT)
    out = {}
    with handle:
        cases = sorted(name for name in handle if name.startswith("case_"))
        if not cases:
            raise InputError(path, "case_<X>", "no case group")
        for where in cases:
            group = handle[where]
            time_s = _dataset(path, group, where, "time_s", (None,))
            ids = _dataset(path, group, where, "marker_ids", (None,))
            n_t, n_m = time_s.size, ids.size
            reference = _dataset(path, group, where, "reference_mm", (n_m, 3))
            gradient = _dataset(path, group, where, "gradient", (n_t, n_m, 3, 3))
            baseline = _dataset(path, group, where, "baseline_mm", (n_t, n_m, 3))
            sectors = tuple(str(name) for name in group.attrs.get("sector_names", ()))
            n_s = len(sectors)
            values, stacks, slopes, strain, strain_slope = {}, {}, {}, {}, {}
            for name in (
                key for key in group if isinstance(group[key], h5py.Group) and key != "model_error"
            ):
                runs = group[name]
                values[name] = _dataset(path, runs, f"{where}/{name}", "values", (None,))
                n_r = values[name].size
                if np.any(np.diff(values[name]) <= 0):
                    raise InputError(path, f"{where}/{name}/values", "not increasing")
                stacks[name] = _dataset(
                    path, runs, f"{where}/{name}", "displacement_mm", (n_r, n_t, n_m, 3)
                )
                slopes[name] = _dataset(path, runs, f"{where}/{name}", "slope", (n_r, n_t, n_m, 3))
                if sectors:
                    strain[name] = _dataset(
                        path, runs, f"{where}/{name}", "strain", (n_r, n_t, n_s, 3)
                    )
                    strain_slope[name] = _dataset(
                        path, runs, f"{where}/{name}", "strain_slope", (n_r, n_t, n_s, 3)
                    )
            marker_errors: dict[str, np.ndarray] = {}
            strain_errors: dict[str, np.ndarray] = {}
            for source in group.get("model_error", {}):
                at = f"{where}/model_error/{source}"
                errors_of = group["model_error"][source]
                if "marker_mm" in errors_of or not sectors:
                    marker_errors[source] = _dataset(
                        path, errors_of, at, "marker_mm", (n_t, n_m, 3)
                    )
                if sectors and ("strain" in errors_of or source in marker_errors):
                    strain_errors[source] = _dataset(path, errors_of, at, "strain", (n_t, n_s, 3))
            out[where.split("_", 1)[1]] = CaseTrajectories(
                time_s,
                tuple(int(i) for i in ids),
                values,
                stacks,
                reference,
                gradient,
                slopes,
                baseline,
                sector_names=sectors,
                strain=strain if sectors else None,
                strain_slope=strain_slope if sectors else None,
                baseline_strain=_dataset(path, group, where, "baseline_strain", (n_t, n_s, 3))
                if sectors
                else None,
                model_error_mm=marker_errors,
                strain_model_error=strain_errors,
            )
    return out
