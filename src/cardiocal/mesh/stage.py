"""The mesh stage as the workflow runs it: file in, file out (called by workflow/scripts/)."""

from __future__ import annotations

import csv
import io
import logging
from pathlib import Path
from typing import Any

import numpy as np
import SimpleITK as sitk

from cardiocal.imaging.mri import write_nifti
from cardiocal.imaging.segment import SegmentationParams, read_stack, segment
from cardiocal.io import Meta, atomic_path, write_json
from cardiocal.mesh.build import MeshSettings, build_mesh
from cardiocal.mesh.measure import quality_table
from cardiocal.mesh.store import export_vtu, import_mesh

log = logging.getLogger("cardiocal")


def run_segment_mri(
    stack: str | Path,
    mask_path: str | Path,
    level_path: str | Path,
    summary_path: str | Path,
    section: dict,
    provenance: dict,
) -> dict[str, Any]:
    """Segment ``stack``; write the mask (uint8), the grey-level function (float32) and a
    JSON summary."""
    result = segment(stack, SegmentationParams.from_config(section))
    level = sitk.GetImageFromArray(result.level().astype(np.float32))
    level.CopyInformation(result.reference)
    write_nifti(result.image(), mask_path)
    write_nifti(level, level_path)
    summary = {
        "threshold": result.threshold,
        "contrast": result.contrast,
        "body_volume_ml": result.volume_ml,
        "removed_objects_ml": result.removed_objects_ml,
        "filled_holes_ml": result.filled_holes_ml,
        "cavity_openings": result.cavity_openings,
        "units": {"threshold": "image units", "contrast": "image units", "body_volume_ml": "mL"},
    }
    write_json(summary_path, summary, Meta(params=provenance, inputs=(str(stack),)))
    return summary


def run_build_mesh(
    source: str,
    input_path: str | Path,
    mesh_path: str | Path,
    vtu_path: str | Path,
    quality_path: str | Path,
    settings: dict,
    tags: dict,
    provenance: dict,
    threads: int = 1,
) -> dict[str, float]:
    """Mesh the segmented body (``source`` 'segmentation') or import a user's mesh ('file')."""
    if source == "file":
        mesh = import_mesh(input_path, tags)
    else:
        level_image = read_stack(input_path)
        level = sitk.GetArrayFromImage(level_image)
        mesh = build_mesh(
            level, level_image, MeshSettings(**settings), source=str(input_path), threads=threads
        )
    table = quality_table(mesh.nodes_mm, mesh.tetra10)
    table.update({f"{name}_volume_ml": value for name, value in mesh.volumes_ml().items()})
    table.update({f"{tag}_facets": int(len(f)) for tag, f in mesh.boundaries.items()})
    meta = Meta(params=provenance, inputs=(str(input_path),))
    mesh.write_h5(mesh_path, meta)
    export_vtu(mesh, vtu_path)
    write_quality_csv(quality_path, table)
    return table


def write_quality_csv(path: str | Path, table: dict[str, float]) -> None:
    """Two-column table ``metric,value`` (atomic)."""
    buffer = io.StringIO()
    writer = csv.writer(buffer)
    writer.writerow(["metric", "value"])
    for key, value in table.items():
        writer.writerow([key, value])
    with atomic_path(path) as tmp:
        tmp.write_text(buffer.getvalue())
