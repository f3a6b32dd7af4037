"""Figures of the mesh stage: MRI slices with the meshed contour, 3D mesh coloured by tag."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import SimpleITK as sitk  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402

from cardiocal.io import atomic_path  # noqa: E402
from cardiocal.mesh.store import PhantomMesh  # noqa: E402
from cardiocal.mesh.tags import TAGS  # noqa: E402

COLOURS = {
    "base": "tab:orange",
    "apex": "tab:purple",
    "lv_endo": "tab:blue",
    "rv_endo": "tab:green",
    "epi": "tab:red",
}


def plane_cut(points: np.ndarray, facets: np.ndarray, z: float) -> np.ndarray:
    """Segments (n, 2, 2) in (x, y) where the plane z cuts the facets' corner triangles."""
    tri = points[facets[:, :3]]
    d = tri[:, :, 2] - z
    segments = []
    for i, j in ((0, 1), (1, 2), (2, 0)):
        crossing = (d[:, i] * d[:, j]) < 0
        t = d[crossing, i] / (d[crossing, i] - d[crossing, j])
        segments.append(
            (
                np.flatnonzero(crossing),
                tri[crossing, i, :2] + t[:, None] * (tri[crossing, j, :2] - tri[crossing, i, :2]),
            )
        )
    ends: dict[int, list[np.ndarray]] = {}
    for index, xy in segments:
        for k, p in zip(index.tolist(), xy, strict=True):
            ends.setdefault(k, []).append(p)
    return np.array([v[:2] for v in ends.values() if len(v) >= 2]).reshape(-1, 2, 2)


def plot_segmentation_slices(
    image: sitk.Image,
    mesh: PhantomMesh,
    out: str | Path,
    mask: np.ndarray | None = None,
    slices: int = 8,
) -> None:
    """Grid of short-axis slices of the MRI ``image`` with the segmentation's contour (``mask``,
    an array of the image's shape: yellow, if given) and the mesh boundary cut by each slice
    plane."""
    from skimage import measure

    array = sitk.GetArrayFromImage(image)
    spacing, origin = np.asarray(image.GetSpacing()), np.asarray(image.GetOrigin())
    zs = origin[2] + spacing[2] * np.arange(array.shape[0])
    inside = np.flatnonzero((zs < mesh.base_z_mm) & (zs > mesh.apex_z_mm))
    picks = inside[np.linspace(0, inside.size - 1, slices).round().astype(int)]
    extent = [
        origin[0] - spacing[0] / 2,
        origin[0] + spacing[0] * (array.shape[2] - 0.5),
        origin[1] - spacing[1] / 2,
        origin[1] + spacing[1] * (array.shape[1] - 0.5),
    ]
    fig, axes = plt.subplots(2, (slices + 1) // 2, figsize=(3.2 * ((slices + 1) // 2), 7.5))
    for ax, k in zip(axes.flat, picks, strict=False):
        ax.imshow(array[k], cmap="gray", origin="lower", extent=extent)
        if mask is not None:
            for contour in measure.find_contours(mask[k].astype(float), 0.5):
                ax.plot(
                    origin[0] + spacing[0] * contour[:, 1],
                    origin[1] + spacing[1] * contour[:, 0],
                    color="yellow",
                    lw=0.8,
                    ls="--",
                )
        for tag in ("epi", "lv_endo", "rv_endo"):
            cut = plane_cut(mesh.nodes_mm, mesh.boundaries[tag], zs[k])
            ax.add_collection(LineCollection(cut, colors=COLOURS[tag], linewidths=1.0))  # type: ignore[arg-type]  # (n, 2, 2) segments
        ax.set_title(f"slice {k}: z = {zs[k]:.0f} mm", fontsize=9)
        ax.set_xlim(-45, 65)
        ax.set_ylim(-50, 50)
        ax.set_xlabel("x (mm)", fontsize=8)
        ax.set_ylabel("y (mm)", fontsize=8)
        ax.tick_params(labelsize=7)
    fig.suptitle(
        "MRI short-axis slices: segmentation (yellow, "
        "dashed) and meshed boundary (red epi, blue LV endo, green RV endo)"
    )
    fig.tight_layout()
    _save(fig, out)


def plot_mesh_tags(mesh: PhantomMesh, out: str | Path) -> None:
    """3D views of the boundary facets coloured by tag: from above, from below, the
    endocardia alone."""
    fig = plt.figure(figsize=(18, 6))
    views = (
        ("from above: base, epicardium", TAGS, 25, -60),
        ("from below: apex plane", TAGS, -30, -60),
        ("inside: LV and RV endocardium, base", ("base", "lv_endo", "rv_endo"), 25, -120),
    )
    for panel, (title, tags, elevation, azimuth) in enumerate(views):
        ax = fig.add_subplot(1, 3, panel + 1, projection="3d")
        tri = np.concatenate([mesh.nodes_mm[mesh.boundaries[t][:, :3]] for t in tags])
        colours = np.concatenate([[COLOURS[t]] * len(mesh.boundaries[t]) for t in tags])
        # one collection: matplotlib sorts faces by depth only within a collection
        ax.add_collection3d(
            Poly3DCollection(tri, facecolors=colours, edgecolor="k", linewidths=0.1)
        )
        lo, hi = mesh.nodes_mm.min(axis=0), mesh.nodes_mm.max(axis=0)
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_zlim(lo[2], hi[2])
        ax.set_box_aspect(hi - lo)
        ax.view_init(elev=elevation, azim=azimuth)
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
        ax.set_zlabel("z (mm)")
        ax.set_title(title)
    handles = [plt.Rectangle((0, 0), 1, 1, color=COLOURS[t]) for t in TAGS]
    fig.legend(handles, TAGS, loc="lower center", ncol=5)
    fig.suptitle(f"{len(mesh.tetra10)} ten-node tetrahedra, {len(mesh.nodes_mm)} nodes")
    _save(fig, out)


def _save(fig: plt.Figure, out: str | Path) -> None:
    out = Path(out)
    with atomic_path(out) as tmp:
        fig.savefig(tmp, dpi=110, format=out.suffix.lstrip("."))
    plt.close(fig)
