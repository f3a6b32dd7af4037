"""Figures of the phantom simulation, each the analogue of a figure of Zhu et al. 2014."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from cardiocal.phantom.compare import simulated_at_frames
from cardiocal.phantom.fe_store import CYLINDRICAL, REPORT_STATES, PhantomCase
from cardiocal.phantom.markers import MeasuredComponent
from cardiocal.phantom.simulate import PhantomRun
from cardiocal.plots.common import plt, save_figure

LABEL = {
    "rr": r"$E_{rr}$",
    "tt": r"$E_{\theta\theta}$",
    "zz": r"$E_{zz}$",
    "rt": r"$E_{r\theta}$",
    "rz": r"$E_{rz}$",
    "tz": r"$E_{\theta z}$",
}


def plot_markers(
    path: str | Path, run: PhantomRun, measured: list[MeasuredComponent], case: str, metrics: dict
) -> None:
    """Fig 5: v and w (mm) of each surface marker, measured (circles, offset-corrected) and FE."""
    markers = sorted({m.marker for m in measured})
    figure, axes = plt.subplots(
        2, len(markers), figsize=(3.2 * len(markers), 5.6), sharex=True, squeeze=False
    )
    for column, marker in enumerate(markers):
        for row, component in enumerate(("v", "w")):
            axis = axes[row, column]
            for m in measured:
                if m.marker != marker or m.component != component:
                    continue
                model = simulated_at_frames(run, m)
                offset = np.mean(m.position_mm - model)
                axis.plot(
                    m.time_s,
                    m.position_mm - offset,
                    "o",
                    ms=2.2,
                    mfc="none",
                    color="0.35",
                    label="measured",
                )
                axis.plot(m.time_s, model, "-", color="k", lw=1.4, label="FE (base fixed)")
                rmse = metrics["rmse_mm"][f"marker{marker}"][component]
                axis.set_title(f"marker {marker}: {component}  (RMSE {rmse:.2f} mm)", fontsize=9)
            axis.grid(alpha=0.3)
            axis.set_ylabel(f"{component} (mm)")
        axes[1, column].set_xlabel("time (s)")
    axes[0, 0].legend(fontsize=7)
    figure.suptitle(f"Case {case}: surface markers, measured against the FE model")
    figure.tight_layout()
    save_figure(figure, path)


def plot_volumes(path: str | Path, cases: Mapping[str, PhantomCase]) -> None:
    """Fig 11: LV (solid) and RV (dotted) cavity volume change (%, eq. 13) over the cycle."""
    figure, axis = plt.subplots(figsize=(6.5, 4))
    for index, (name, case) in enumerate(sorted(cases.items())):
        for cavity, style in (("lv", "-"), ("rv", ":")):
            if cavity in case.cavity_volume_mm3:
                axis.plot(
                    case.time_s,
                    case.volume_change_percent(cavity),
                    style,
                    color=f"C{index}",
                    label=f"case {name} {cavity.upper()}",
                )
    axis.axhline(0, color="0.6", lw=0.8)
    axis.set_xlabel("time (s)")
    axis.set_ylabel("cavity volume change (%)")
    axis.legend(fontsize=8)
    axis.grid(alpha=0.3)
    save_figure(figure, path)


def plot_transmural(path: str | Path, cases: Mapping[str, PhantomCase]) -> None:
    """Figs 13-14: the six cylindrical Green strains along each transmural path, endo (0) to epi
    (1), at the largest extension of every case (and at the largest compression)."""
    paths = sorted(next(iter(cases.values())).paths)
    figure, axes = plt.subplots(
        len(cases) * 2, len(paths), figsize=(3.6 * len(paths), 2.8 * len(cases) * 2), squeeze=False
    )
    row = 0
    for name, case in sorted(cases.items()):
        for label in REPORT_STATES:
            for column, path_name in enumerate(paths):
                transmural = case.paths[path_name]
                axis = axes[row, column]
                for component in CYLINDRICAL:
                    axis.plot(
                        transmural.transmural_fraction,
                        transmural.strain[label][component],
                        label=LABEL[component],
                    )
                axis.set_title(
                    f"case {name}, path {path_name}, {label} "
                    f"(t = {transmural.time_s[label]:.2f} s)",
                    fontsize=8,
                )
                axis.grid(alpha=0.3)
                axis.set_xlabel("endocardium -> epicardium")
            axes[row, 0].set_ylabel("Green strain")
            row += 1
    axes[0, -1].legend(fontsize=7, ncol=2)
    figure.tight_layout()
    save_figure(figure, path)


def plot_shape(path: str | Path, mesh, cases: Mapping[str, PhantomCase]) -> None:
    """Figs 6-7: undeformed and deformed (largest extension) outer surface of every case."""
    epi = mesh.facets[:, mesh.boundaries["epi"]]
    triangles = epi.T
    figure = plt.figure(figsize=(4.2 * (1 + len(cases)), 5))
    views = [("undeformed", np.zeros_like(mesh.doflocs.T))]
    for name, case in sorted(cases.items()):
        state = case.fields["extension"]
        views.append((f"case {name}, t = {state.time_s:.2f} s", state.displacement_mm))
    for index, (title, displacement) in enumerate(views):
        axis = figure.add_subplot(1, len(views), index + 1, projection="3d")
        xyz = mesh.p.T + displacement[: mesh.p.shape[1]]
        magnitude = np.linalg.norm(displacement[: mesh.p.shape[1]], axis=1)
        surface = axis.plot_trisurf(
            xyz[:, 0],
            xyz[:, 1],
            xyz[:, 2],
            triangles=triangles,
            cmap="viridis",
            linewidth=0.1,
            edgecolor="0.3",
            antialiased=True,
        )
        surface.set_array(magnitude[triangles].mean(axis=1))
        axis.set_title(title, fontsize=9)
        axis.set_xlabel("x (mm)")
        axis.set_ylabel("y (mm)")
        axis.set_zlabel("z (mm)")
        axis.set_box_aspect((1, 1, 1.3))
        axis.view_init(elev=15, azim=-60)
    figure.tight_layout()
    save_figure(figure, path)


def plot_stress(path: str | Path, mesh, case: PhantomCase, name: str) -> None:
    """Fig 10: Cauchy stress components (kPa) on the section y = 0 at the largest extension
    (element centroids within half an element of the plane)."""
    stress, time_s = case.fields["extension"].cauchy_kpa, case.fields["extension"].time_s
    centroids = mesh.p[:, mesh.t].mean(axis=1).T
    size = np.cbrt(
        np.abs(
            np.linalg.det(
                np.stack(
                    [mesh.p[:, mesh.t[i]] - mesh.p[:, mesh.t[0]] for i in (1, 2, 3)], axis=-1
                ).transpose(1, 0, 2)
            )
        )
        / 6.0
    )
    near = np.abs(centroids[:, 1]) < 0.6 * np.median(size) * 2
    components = [
        ("$\\sigma_{11}$", 0, 0),
        ("$\\sigma_{22}$", 1, 1),
        ("$\\sigma_{33}$", 2, 2),
        ("$\\sigma_{13}$", 0, 2),
    ]
    figure, axes = plt.subplots(
        1, len(components), figsize=(3.6 * len(components), 4.6), sharey=True
    )
    for axis, (label, i, j) in zip(axes, components, strict=True):
        values = stress[near, i, j]
        limit = np.percentile(np.abs(values), 98)
        points = axis.scatter(
            centroids[near, 0],
            centroids[near, 2],
            c=values,
            s=9,
            cmap="coolwarm",
            vmin=-limit,
            vmax=limit,
        )
        figure.colorbar(points, ax=axis, shrink=0.8, label="kPa")
        axis.set_title(label)
        axis.set_xlabel("x (mm)")
        axis.set_aspect("equal")
    axes[0].set_ylabel("z (mm)")
    figure.suptitle(
        f"Case {name}: Cauchy stress on the "
        f"section y = 0 at the largest extension (t = {time_s:.2f} s)"
    )
    figure.tight_layout()
    save_figure(figure, path)
