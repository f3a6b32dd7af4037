"""A corpus of malformed inputs as a lab would make them, across every raw format and the config.

Each :class:`Case` edits a copy of the shipped raw data (or of the shipped config) and runs the
entry point a rule runs first on it: the marker motion fit
(:func:`cardiocal.motion.run_fit_apex_motion`, which writes an HDF5 file), the papillary reader,
the pressure-volume loop reader, the MRI stack reader, the tagged-series reader with the check of
its frame times against the simulated cycle, the sector reader, the workflow's config checks. The
right answer is one :class:`InputError` line
naming the file (``file``: its name; ``config`` for the config) and the field, and no output
written. :func:`run` gives the line for the docs table (benchmarks/bad_input_corpus.py).
"""

from __future__ import annotations

import copy
import shutil
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import h5py
import numpy as np

REPO = Path(__file__).resolve().parents[2]
RAW = REPO / "data" / "raw"


@dataclass(frozen=True)
class Case:
    fmt: str  # the raw format (its file) or "config"
    what: str  # the mistake, in a user's words
    edit: Callable[[Path], None]  # edits the copy of data/raw (or of the config, for fmt "config")
    file: str  # the file the line must name
    field: str | None  # the field it must name (None: the file alone, e.g. its bytes)


# -- edits of text files ---------------------------------------------------------------------------


def lines_of(path: Path, change: Callable[[list[str]], list[str]]) -> None:
    path.write_text("\n".join(change(path.read_text().splitlines())) + "\n")


def replace_text(relative: str, old: str, new: str, count: int = 1) -> Callable[[Path], None]:
    def edit(root: Path) -> None:
        path = root / relative
        text = path.read_text()
        assert old in text, (relative, old)
        path.write_text(text.replace(old, new, count))

    return edit


def column(
    relative: str, name: str, change: Callable[[str], str], rows: slice = slice(None)
) -> Callable[[Path], None]:
    """Change the cells of one CSV column (on ``rows`` of the data)."""

    def edit(root: Path) -> None:
        def apply(lines):
            header = lines[0].split(",")
            k = header.index(name)
            body = lines[1:]
            for i in range(len(body))[rows]:
                cells = body[i].split(",")
                cells[k] = change(cells[k])
                body[i] = ",".join(cells)
            return [lines[0]] + body

        lines_of(root / relative, apply)

    return edit


def scaled(factor: float, digits: int = 6) -> Callable[[str], str]:
    return lambda cell: cell if cell == "" else f"{float(cell) * factor:.{digits}g}"


def drop_column(relative: str, name: str) -> Callable[[Path], None]:
    def edit(root: Path) -> None:
        def apply(lines):
            k = lines[0].split(",").index(name)
            return [",".join(c for j, c in enumerate(line.split(",")) if j != k) for line in lines]

        lines_of(root / relative, apply)

    return edit


def line_edit(relative: str, change: Callable[[list[str]], list[str]]) -> Callable[[Path], None]:
    return lambda root: lines_of(root / relative, change)


def write_bytes(relative: str, data: bytes | Callable[[bytes], bytes]) -> Callable[[Path], None]:
    def edit(root: Path) -> None:
        path = root / relative
        path.write_bytes(data(path.read_bytes()) if callable(data) else data)

    return edit


def folder_instead(relative: str) -> Callable[[Path], None]:
    def edit(root: Path) -> None:
        (root / relative).unlink()
        (root / relative).mkdir()

    return edit


def removed(relative: str) -> Callable[[Path], None]:
    return lambda root: (root / relative).unlink()


def latin1(relative: str) -> Callable[[Path], None]:
    """A Latin-1 degree sign in a comment line at the end."""
    return write_bytes(relative, lambda data: data + "# 25 \u00b0C\n".encode("latin-1"))


def h5_edit(relative: str, change: Callable[[h5py.File], None]) -> Callable[[Path], None]:
    def edit(root: Path) -> None:
        with h5py.File(root / relative, "a") as handle:
            change(handle)

    return edit


def swap_first_rows_of(key_columns: tuple[int, ...]) -> Callable[[list[str]], list[str]]:
    """Swap the first two rows of one series (time then goes backwards)."""

    def apply(lines):
        def key(line):
            return tuple(line.split(",")[k] for k in key_columns)

        second = next(i for i in range(2, len(lines)) if key(lines[i]) == key(lines[1]))
        lines[1], lines[second] = lines[second], lines[1]
        return lines

    return apply


def nifti_edit(change: Callable[[Any], Any]) -> Callable[[Path], None]:
    """Rewrite the stack through SimpleITK after ``change(image)``."""

    def edit(root: Path) -> None:
        import SimpleITK as sitk

        path = root / "mri" / "short_axis.nii.gz"
        sitk.WriteImage(change(sitk.ReadImage(str(path))), str(path))

    return edit


MARKERS, CAMERAS = "markers/case_A.csv", "markers/cameras.yaml"
TWITCHES, SPECIMEN = "papillary/twitches.csv", "papillary/specimen.yaml"
STACK, TAGGED, SECTORS = "mri/short_axis.nii.gz", "tagged/case_A.h5", "tagged/sectors.yaml"
LOOP, SUBJECT = "pv/loop.csv", "pv/subject.yaml"


def _constant(image):
    import SimpleITK as sitk

    return sitk.Image(image.GetSize(), image.GetPixelID()) + 10


def _spacing(factor):
    def change(image):
        image.SetSpacing(tuple(h * factor for h in image.GetSpacing()))
        return image

    return change


CASES: tuple[Case, ...] = (
    # -- camera marker tracks ------------------------------------------------------------------
    Case("marker tracks", "a column missing", drop_column(MARKERS, "y_px"), "case_A.csv", "y_px"),
    Case(
        "marker tracks",
        "text in a number",
        column(MARKERS, "x_px", lambda c: "abc", slice(4, 5)),
        "case_A.csv",
        "x_px",
    ),
    Case(
        "marker tracks",
        "rows out of time order",
        line_edit(MARKERS, swap_first_rows_of((1, 2))),
        "case_A.csv",
        "time_s",
    ),
    Case(
        "marker tracks",
        "an unknown camera",
        column(MARKERS, "camera", lambda c: "front", slice(1, 2)),
        "case_A.csv",
        "camera",
    ),
    Case(
        "marker tracks",
        "an empty cell",
        column(MARKERS, "y_px", lambda c: "", slice(3, 4)),
        "case_A.csv",
        "y_px",
    ),
    Case(
        "marker tracks",
        "a NaN pixel",
        column(MARKERS, "x_px", lambda c: "nan", slice(6, 7)),
        "case_A.csv",
        "x_px",
    ),
    Case(
        "marker tracks",
        "times in ms",
        column(MARKERS, "time_s", scaled(1000.0)),
        "case_A.csv",
        "time_s",
    ),
    Case(
        "marker tracks",
        "the apex marker left out",
        line_edit(
            MARKERS, lambda ls: [ls[0]] + [row for row in ls[1:] if row.split(",")[2] != "5"]
        ),
        "case_A.csv",
        "marker",
    ),
    Case(
        "marker tracks",
        "a decimal comma (a surplus field)",
        column(MARKERS, "y_px", lambda c: c.replace(".", ","), slice(2, 3)),
        "case_A.csv",
        None,
    ),
    Case("marker tracks", "Latin-1 text", latin1(MARKERS), "case_A.csv", None),
    Case(
        "marker tracks",
        "a header and no rows",
        line_edit(MARKERS, lambda ls: ls[:1]),
        "case_A.csv",
        None,
    ),
    Case(
        "marker tracks",
        "a folder where the file belongs",
        folder_instead(MARKERS),
        "case_A.csv",
        None,
    ),
    Case("marker tracks", "the file missing", removed(MARKERS), "case_A.csv", None),
    # -- camera model --------------------------------------------------------------------------
    Case(
        "camera model",
        "a negative scale",
        replace_text(CAMERAS, "scale_mm_per_px: 0.2", "scale_mm_per_px: -0.2"),
        "cameras.yaml",
        "cameras.apex.scale_mm_per_px",
    ),
    Case(
        "camera model",
        "the scale in m per pixel",
        replace_text(CAMERAS, "scale_mm_per_px: 0.2", "scale_mm_per_px: 0.0002", 3),
        "cameras.yaml",
        "apex_plane",
    ),
    Case(
        "camera model",
        "the apex-plane centre in m",
        replace_text(CAMERAS, "- -70.0", "- -0.07"),
        "cameras.yaml",
        "apex_plane",
    ),
    Case(
        "camera model",
        "a misspelt key",
        replace_text(CAMERAS, "scale_mm_per_px: 0.2", "scale_mm_per_pix: 0.2"),
        "cameras.yaml",
        "cameras.apex.scale_mm_per_pix",
    ),
    Case(
        "camera model",
        "the apex plane left out",
        line_edit(
            CAMERAS,
            lambda ls: ls[: next(i for i, row in enumerate(ls) if row.startswith("apex_plane"))],
        ),
        "cameras.yaml",
        "(top level)",
    ),
    Case(
        "camera model",
        "a NaN scale",
        replace_text(CAMERAS, "scale_mm_per_px: 0.2", "scale_mm_per_px: .nan"),
        "cameras.yaml",
        "cameras.apex.scale_mm_per_px",
    ),
    Case(
        "camera model",
        "an axis that is no axis",
        replace_text(CAMERAS, "image_x_axis: +x", "image_x_axis: +q"),
        "cameras.yaml",
        "cameras.apex.image_x_axis",
    ),
    Case(
        "camera model",
        "not YAML",
        write_bytes(CAMERAS, b"cameras: [apex: {\n"),
        "cameras.yaml",
        None,
    ),
    Case("camera model", "Latin-1 text", latin1(CAMERAS), "cameras.yaml", None),
    # -- papillary twitches ----------------------------------------------------------------------
    Case(
        "papillary twitches",
        "a column missing",
        drop_column(TWITCHES, "force_mn"),
        "twitches.csv",
        "force_mn",
    ),
    Case(
        "papillary twitches",
        "forces in N",
        column(TWITCHES, "force_mn", scaled(1e-3)),
        "twitches.csv",
        "force_mn",
    ),
    Case(
        "papillary twitches",
        "lengths in m",
        column(TWITCHES, "length_mm", scaled(1e-3)),
        "twitches.csv",
        "length_mm",
    ),
    Case(
        "papillary twitches",
        "forces in uN",
        column(TWITCHES, "force_mn", scaled(1e3)),
        "twitches.csv",
        "force_mn",
    ),
    Case(
        "papillary twitches",
        "text in a number",
        column(TWITCHES, "force_mn", lambda c: "twelve", slice(5, 6)),
        "twitches.csv",
        "force_mn",
    ),
    Case(
        "papillary twitches",
        "a NaN force",
        column(TWITCHES, "force_mn", lambda c: "nan", slice(5, 6)),
        "twitches.csv",
        "force_mn",
    ),
    Case(
        "papillary twitches",
        "rows out of time order",
        line_edit(TWITCHES, lambda ls: [ls[0], ls[2], ls[1], *ls[3:]]),
        "twitches.csv",
        "time_s",
    ),
    Case(
        "papillary twitches",
        "a decimal comma (a surplus field)",
        column(TWITCHES, "force_mn", lambda c: c.replace(".", ","), slice(7, 8)),
        "twitches.csv",
        None,
    ),
    Case("papillary twitches", "Latin-1 text", latin1(TWITCHES), "twitches.csv", None),
    Case(
        "papillary twitches",
        "a header and no rows",
        line_edit(TWITCHES, lambda ls: ls[:1]),
        "twitches.csv",
        None,
    ),
    Case("papillary twitches", "the file missing", removed(TWITCHES), "twitches.csv", None),
    # -- papillary specimen ----------------------------------------------------------------------
    Case(
        "papillary specimen",
        "a negative radius",
        replace_text(SPECIMEN, "radius_mm: 1.3", "radius_mm: -1.3"),
        "specimen.yaml",
        "radius_mm",
    ),
    Case(
        "papillary specimen",
        "the radius in m",
        replace_text(SPECIMEN, "radius_mm: 1.3", "radius_mm: 0.0013"),
        "specimen.yaml",
        None,
    ),
    Case(
        "papillary specimen",
        "a misspelt key",
        replace_text(SPECIMEN, "radius_mm: 1.3", "radius: 1.3"),
        "specimen.yaml",
        "radius",
    ),
    Case(
        "papillary specimen",
        "the length left out",
        line_edit(SPECIMEN, lambda ls: [row for row in ls if not row.startswith("length_mm")]),
        "specimen.yaml",
        "(top level)",
    ),
    Case(
        "papillary specimen",
        "a NaN length",
        replace_text(SPECIMEN, "length_mm: 5.0", "length_mm: .nan"),
        "specimen.yaml",
        "length_mm",
    ),
    Case("papillary specimen", "Latin-1 text", latin1(SPECIMEN), "specimen.yaml", None),
    Case(
        "papillary specimen",
        "a folder where the file belongs",
        folder_instead(SPECIMEN),
        "specimen.yaml",
        None,
    ),
    # -- MRI stack ---------------------------------------------------------------------------------
    Case(
        "MRI stack",
        "truncated to 98 % of its bytes",
        write_bytes(STACK, lambda data: data[: int(0.98 * len(data))]),
        "short_axis.nii.gz",
        None,
    ),
    Case(
        "MRI stack",
        "a text file",
        write_bytes(STACK, b"this is not an image\n"),
        "short_axis.nii.gz",
        None,
    ),
    Case(
        "MRI stack", "the spacing in m", nifti_edit(_spacing(1e-3)), "short_axis.nii.gz", "spacing"
    ),
    Case("MRI stack", "a constant image", nifti_edit(_constant), "short_axis.nii.gz", "intensity"),
    Case(
        "MRI stack",
        "a folder where the file belongs",
        folder_instead(STACK),
        "short_axis.nii.gz",
        None,
    ),
    Case("MRI stack", "the file missing", removed(STACK), "short_axis.nii.gz", None),
    # -- tagged MRI series -----------------------------------------------------------------------
    Case(
        "tagged series",
        "a CSV under the HDF5 name",
        write_bytes(TAGGED, b"time_s,frame\n0,1\n"),
        "case_A.h5",
        None,
    ),
    Case(
        "tagged series",
        "truncated to half its bytes",
        write_bytes(TAGGED, lambda data: data[: len(data) // 2]),
        "case_A.h5",
        None,
    ),
    Case(
        "tagged series",
        "the frames left out",
        h5_edit(TAGGED, lambda h: h.__delitem__("frames")),
        "case_A.h5",
        "frames",
    ),
    Case(
        "tagged series",
        "slice axes of length 10",
        h5_edit(
            TAGGED,
            lambda h: h.attrs.__setitem__("slice_axes", 10.0 * np.asarray(h.attrs["slice_axes"])),
        ),
        "case_A.h5",
        "slice_axes",
    ),
    Case(
        "tagged series",
        "slice axes of zeros",
        h5_edit(TAGGED, lambda h: h.attrs.__setitem__("slice_axes", np.zeros((2, 3)))),
        "case_A.h5",
        "slice_axes",
    ),
    Case(
        "tagged series",
        "frame times in ms",
        h5_edit(
            TAGGED,
            lambda h: h["frame_time_s"].__setitem__(slice(None), 1000.0 * h["frame_time_s"][()]),
        ),
        "case_A.h5",
        "frame_time_s",
    ),
    Case(
        "tagged series",
        "frame times out of order",
        h5_edit(
            TAGGED,
            lambda h: h["frame_time_s"].__setitem__(slice(0, 2), h["frame_time_s"][()][[1, 0]]),
        ),
        "case_A.h5",
        "frame_time_s",
    ),
    Case(
        "tagged series",
        "the pixel spacing left out",
        h5_edit(TAGGED, lambda h: h.attrs.__delitem__("pixel_spacing_mm")),
        "case_A.h5",
        "pixel_spacing_mm",
    ),
    Case(
        "tagged series",
        "a NaN slice origin",
        h5_edit(TAGGED, lambda h: h.attrs.__setitem__("slice_origin_mm", [np.nan, 0.0, 0.0])),
        "case_A.h5",
        "slice_origin_mm",
    ),
    # -- tagged sectors ----------------------------------------------------------------------------
    Case(
        "tagged sectors",
        "a polygon outside the image",
        lambda root: (root / SECTORS).write_text(
            "sectors:\n  A: {polygon_mm: [[0, 0], [10, 0], [10, 900]]}\n"
        ),
        "sectors.yaml",
        "sectors.A.polygon_mm",
    ),
    Case(
        "tagged sectors",
        "a polygon of two points",
        lambda root: (root / SECTORS).write_text(
            "sectors:\n  A: {polygon_mm: [[0, 0], [10, 0]]}\n"
        ),
        "sectors.yaml",
        "sectors.A.polygon_mm",
    ),
    Case(
        "tagged sectors",
        "a misspelt key",
        lambda root: (root / SECTORS).write_text(
            "sectors:\n  A: {polygon: [[0, 0], [10, 0], [10, 10]]}\n"
        ),
        "sectors.yaml",
        "sectors.A.polygon",
    ),
    Case(
        "tagged sectors",
        "not YAML",
        write_bytes(SECTORS, b"sectors: {A: [\n"),
        "sectors.yaml",
        None,
    ),
    # -- pressure-volume loop ----------------------------------------------------------------------
    Case("PV loop", "a column missing", drop_column(LOOP, "volume_m3"), "loop.csv", "volume_m3"),
    Case(
        "PV loop",
        "pressures in mmHg",
        column(LOOP, "pressure_pa", scaled(1.0 / 133.322)),
        "loop.csv",
        "pressure_pa",
    ),
    Case(
        "PV loop",
        "pressures in kPa",
        column(LOOP, "pressure_pa", scaled(1e-3)),
        "loop.csv",
        "pressure_pa",
    ),
    Case(
        "PV loop", "volumes in mL", column(LOOP, "volume_m3", scaled(1e6)), "loop.csv", "volume_m3"
    ),
    Case("PV loop", "times in ms", column(LOOP, "time_s", scaled(1e3)), "loop.csv", "time_s"),
    Case(
        "PV loop",
        "rows out of time order",
        line_edit(LOOP, lambda ls: [ls[0], ls[2], ls[1], *ls[3:]]),
        "loop.csv",
        "time_s",
    ),
    Case(
        "PV loop",
        "a dropped sample",
        line_edit(LOOP, lambda ls: ls[:100] + ls[101:]),
        "loop.csv",
        "time_s",
    ),
    Case(
        "PV loop",
        "less than two beats",
        line_edit(LOOP, lambda ls: ls[:1000]),
        "loop.csv",
        "time_s",
    ),
    Case(
        "PV loop",
        "a NaN pressure",
        column(LOOP, "pressure_pa", lambda c: "nan", slice(9, 10)),
        "loop.csv",
        "pressure_pa",
    ),
    Case("PV loop", "Latin-1 text", latin1(LOOP), "loop.csv", None),
    Case("PV loop", "the file missing", removed(LOOP), "loop.csv", None),
    Case(
        "PV subject",
        "the period for the heart rate",
        replace_text(SUBJECT, "heart_rate_bpm: 75.0", "heart_rate_bpm: 0.8"),
        "subject.yaml",
        "heart_rate_bpm",
    ),
    Case(
        "PV subject",
        "a first beat after the recording",
        replace_text(SUBJECT, "first_beat_s: 0.137", "first_beat_s: 137.0"),
        "subject.yaml",
        "first_beat_s",
    ),
    Case(
        "PV subject",
        "a misspelt key",
        replace_text(SUBJECT, "heart_rate_bpm:", "heart_rate:"),
        "subject.yaml",
        "heart_rate",
    ),
    Case(
        "PV subject",
        "a negative offset",
        replace_text(
            SUBJECT, "parallel_conductance_m3: 8.0e-06", "parallel_conductance_m3: -8.0e-06"
        ),
        "subject.yaml",
        "parallel_conductance_m3",
    ),
    Case(
        "PV subject",
        "the offset in mL",
        replace_text(SUBJECT, "parallel_conductance_m3: 8.0e-06", "parallel_conductance_m3: 8.0"),
        "subject.yaml",
        "parallel_conductance_m3",
    ),
    Case(
        "PV subject",
        "a NaN heart rate",
        replace_text(SUBJECT, "heart_rate_bpm: 75.0", "heart_rate_bpm: .nan"),
        "subject.yaml",
        "heart_rate_bpm",
    ),
    # -- config ------------------------------------------------------------------------------------
    Case(
        "config",
        "a misspelt key",
        lambda c: c["discrepancy_fiber"].update(max_nfevv=3),
        "config",
        "discrepancy_fiber.max_nfevv",
    ),
    Case(
        "config",
        "a misspelt section",
        lambda c: c.update(discrepancy_fibre={}),
        "config",
        "discrepancy_fibre",
    ),
    Case(
        "config",
        "a NaN time step",
        lambda c: c["fiber"].update(time_step_s=float("nan")),
        "config",
        "fiber.time_step_s",
    ),
    Case(
        "config",
        "a negative time step",
        lambda c: c["fiber"].update(time_step_s=-1e-3),
        "config",
        "fiber.time_step_s",
    ),
    Case(
        "config",
        "an unknown candidate",
        lambda c: c["discrepancy_fiber"].update(candidates=["preload_relaxation"]),
        "config",
        "discrepancy_fiber.candidates",
    ),
    Case(
        "config",
        "no noise draws of the registration's error",
        lambda c: c["strain"]["registration_error"].update(draws=0),
        "config",
        "strain.registration_error.draws",
    ),
    Case(
        "config",
        "an empty candidate list",
        lambda c: c["discrepancy_phantom"].update(candidates=[]),
        "config",
        "discrepancy_phantom.candidates",
    ),
    Case(
        "config",
        "a misspelt free parameter",
        lambda c: c["fiber"]["calibration"]["joint"].append("crossbridge.k00_pa"),
        "config",
        "fiber.calibration.joint",
    ),
    Case(
        "config",
        "a bound that excludes the initial value",
        lambda c: c["fiber"]["calibration"]["bounds"].update({"activation.duration_s": [0.5, 0.9]}),
        "config",
        "fiber.calibration.bounds.activation.duration_s",
    ),
    Case(
        "config",
        "a case name with a space",
        lambda c: c["cases"].update({"case C": {"markers": "markers/case_A.csv"}}),
        "config",
        "cases",
    ),
    Case(
        "config",
        "an atrial pressure that does not close its cycle",
        lambda c: c["cavity0d"]["atrial_pressure"].update(
            pressure_pa=[300.0, 300.0, 700.0, 300.0, 400.0]
        ),
        "config",
        "cavity0d.atrial_pressure.pressure_pa",
    ),
    Case(
        "config",
        "the 0D cavity radius in mm",
        lambda c: c["cavity0d"]["geometry"].update(radius_m=24.9),
        "config",
        "cavity0d.geometry.radius_m",
    ),
    Case(
        "config",
        "the atrial pressure in mmHg",
        lambda c: c["cavity0d"]["atrial_pressure"].update(
            pressure_pa=[2.25, 2.25, 5.25, 2.25, 2.25]
        ),
        "config",
        "cavity0d.atrial_pressure.pressure_pa",
    ),
    Case(
        "config",
        "a distal resistance 1000 times too large",
        lambda c: c["cavity0d"]["circulation"].update(Rd_pa_s_m3=8.25e10),
        "config",
        "cavity0d.circulation.Rd_pa_s_m3",
    ),
    Case(
        "config",
        "the fibre time step in ms",
        lambda c: c["fiber"].update(time_step_s=1.0),
        "config",
        "fiber.time_step_s",
    ),
    Case(
        "config",
        "the 0D time step in ms",
        lambda c: c["cavity0d"].update(time_step_s=2.0),
        "config",
        "cavity0d.time_step_s",
    ),
    Case(
        "config",
        "a motion grid longer than the cycle",
        lambda c: c["motion"].update(grid_step_s=2.0),
        "config",
        "motion.grid_step_s",
    ),
)


#: the bytes of the earlier result every case starts with at the output path
PREVIOUS_RESULT = b"the result of an earlier run\n"


def run_case(case: Case, folder: Path, config: dict) -> tuple[str, list[Path]]:
    """Apply the case to a copy of data/raw (or of the config) in ``folder``, run its entry point
    on it, an earlier result (:data:`PREVIOUS_RESULT`) at the path of its output, and return the
    error line and the output paths of an entry point that writes (none for a reader). Raises
    AssertionError if no InputError is raised."""
    from cardiocal.calibrate.cavity import check_cavity_config
    from cardiocal.calibrate.fiber import check_fiber_settings
    from cardiocal.calibrate.papillary_data import read_papillary
    from cardiocal.calibrate.pv_data import read_pv_loop
    from cardiocal.discrepancy import check_candidates
    from cardiocal.errors import InputError
    from cardiocal.imaging.bsdir import check_frame_times
    from cardiocal.imaging.segment import read_stack
    from cardiocal.imaging.tagged_io import read_sectors, read_tagged_series
    from cardiocal.io import check_config
    from cardiocal.motion import run_fit_apex_motion
    from cardiocal.motion.stage import check_motion_settings

    raw = folder / "raw"
    shutil.copytree(RAW, raw)
    # the entry points that write (the motion fit, run after the config checks too) find a result of
    # an earlier run at their output path, which a failed run must keep; the readers write nothing
    writes = case.fmt in ("marker tracks", "camera model", "config")
    outputs = [folder / "out" / "motion.h5"] if writes else []
    for path in outputs:
        path.parent.mkdir(parents=True)
        path.write_bytes(PREVIOUS_RESULT)
    try:
        if case.fmt == "config":
            changed = copy.deepcopy(config)
            case.edit(changed)
            check_config(changed, REPO / "workflow" / "schemas" / "config.schema.yaml", ["config"])
            check_candidates(changed, "config")
            check_fiber_settings(changed, "config")
            check_motion_settings(changed, "config")
            check_cavity_config(changed, "config")
            run_fit_apex_motion(
                raw / MARKERS, raw / CAMERAS, folder / "out" / "motion.h5", "A", changed["motion"]
            )
        else:
            case.edit(raw)
            if case.fmt in ("marker tracks", "camera model"):
                run_fit_apex_motion(
                    raw / MARKERS,
                    raw / CAMERAS,
                    folder / "out" / "motion.h5",
                    "A",
                    config["motion"],
                )
            elif case.fmt.startswith("papillary"):
                read_papillary(raw / TWITCHES, raw / SPECIMEN)
            elif case.fmt == "MRI stack":
                read_stack(raw / STACK)
            elif case.fmt == "tagged series":  # read, then its frames against the simulated cycle
                check_frame_times(
                    read_tagged_series(raw / TAGGED),
                    np.linspace(0.0, config["motion"]["cycle_period_s"], 21),
                )
            elif case.fmt.startswith("PV"):
                read_pv_loop(raw / LOOP, raw / SUBJECT)
            elif case.fmt == "tagged sectors":
                read_sectors(raw / SECTORS, read_tagged_series(RAW / TAGGED).grid)
    except InputError as error:
        return str(error), outputs
    raise AssertionError(f"{case.fmt}, {case.what}: no InputError")
