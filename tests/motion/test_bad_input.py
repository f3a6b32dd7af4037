"""Malformed raw files give one line naming the file and the field, and no output is written."""

from __future__ import annotations

import shutil

import pytest

from cardiocal.errors import InputError
from cardiocal.motion import run_fit_apex_motion
from cardiocal.synth import markers as synth_markers


@pytest.fixture(scope="module")
def good_raw(tmp_path_factory, truth):
    folder = tmp_path_factory.mktemp("raw")
    synth_markers.synthesize(truth, folder, 5)
    return folder / "markers"


def _corrupt(good_raw, tmp_path, edit):
    shutil.copytree(good_raw, tmp_path / "markers")
    csv_path = tmp_path / "markers" / "case_A.csv"
    lines = csv_path.read_text().splitlines()
    csv_path.write_text("\n".join(edit(lines)) + "\n")
    return csv_path


def _swap_rows(lines):
    """Swap the first two rows of one (camera, marker) series: its time then goes backwards."""

    def key(line):
        return tuple(line.split(",")[1:3])

    first = 1
    second = next(i for i in range(first + 1, len(lines)) if key(lines[i]) == key(lines[first]))
    lines[first], lines[second] = lines[second], lines[first]
    return lines


CASES = {
    "missing column": (
        lambda lines: [",".join(line.split(",")[:4]) for line in lines],
        "y_px",
        "missing column",
    ),
    "text in a number": (
        lambda lines: lines[:5] + [lines[5].replace(lines[5].split(",")[3], "abc")] + lines[6:],
        "x_px",
        "not a number at line 6",
    ),
    "non-monotone time": (_swap_rows, "time_s", "does not increase"),
    "unknown camera": (
        lambda lines: (
            lines[:2]
            + [lines[2].replace(",side,", ",front,").replace(",apex,", ",front,")]
            + lines[3:]
        ),
        "camera",
        "unknown camera 'front'",
    ),
    "empty cell": (
        lambda lines: lines[:4] + [lines[4].rsplit(",", 1)[0] + ","] + lines[5:],
        "y_px",
        "empty value at line 5",
    ),
}


@pytest.mark.parametrize("name", CASES)
def test_malformed_csv(good_raw, tmp_path, name, motion_params):
    edit, field, message = CASES[name]
    csv_path = _corrupt(good_raw, tmp_path, edit)
    out = tmp_path / "motion" / "case_A.h5"
    with pytest.raises(InputError) as error:
        run_fit_apex_motion(
            csv_path, tmp_path / "markers" / "cameras.yaml", out, "A", motion_params
        )
    text = str(error.value)
    assert "\n" not in text
    assert text.startswith(f"{csv_path}: {field}: ")
    assert message in text
    assert not out.exists() and not list(out.parent.glob(out.name + ".*tmp"))


def test_bad_cameras_file(good_raw, tmp_path, motion_params):
    shutil.copytree(good_raw, tmp_path / "markers")
    cameras = tmp_path / "markers" / "cameras.yaml"
    cameras.write_text(
        cameras.read_text().replace("scale_mm_per_px: 0.2", "scale_mm_per_px: -0.2", 1)
    )
    with pytest.raises(InputError, match=r"cameras.yaml: cameras.apex.scale_mm_per_px: "):
        run_fit_apex_motion(
            tmp_path / "markers" / "case_A.csv", cameras, tmp_path / "out.h5", "A", motion_params
        )
    assert not (tmp_path / "out.h5").exists()


def test_missing_file(tmp_path, motion_params):
    with pytest.raises(InputError, match="file not found"):
        run_fit_apex_motion(
            tmp_path / "nope.csv",
            tmp_path / "cameras.yaml",
            tmp_path / "out.h5",
            "A",
            motion_params,
        )


def _times_in_ms(lines):
    return lines[:1] + [
        ",".join([f"{1000 * float(line.split(',')[0]):.1f}", *line.split(",")[1:]])
        for line in lines[1:]
    ]


@pytest.mark.parametrize(
    ("mistake", "edit", "where", "message"),
    [
        (
            "camera scale in m/px",
            lambda text: text.replace("scale_mm_per_px: 0.2", "scale_mm_per_px: 0.0002"),
            "cameras.yaml: apex_plane",
            "a camera scale, origin or the centre in another unit?",
        ),
        (
            "apex-plane centre in m",
            lambda text: text.replace("- -70.0", "- -0.07"),
            "cameras.yaml: apex_plane: ",
            "at rest the apex marker is",
        ),
    ],
)
def test_a_unit_mistake_in_the_camera_model_is_refused_from_the_rig(
    good_raw, tmp_path, motion_params, mistake, edit, where, message
):
    """The apex marker must sit on the disk's rim and at rest at the plane's depth."""
    shutil.copytree(good_raw, tmp_path / "markers")
    cameras = tmp_path / "markers" / "cameras.yaml"
    edited = edit(cameras.read_text())
    assert edited != cameras.read_text(), mistake
    cameras.write_text(edited)
    out = tmp_path / "out.h5"
    with pytest.raises(InputError) as error:
        run_fit_apex_motion(tmp_path / "markers" / "case_A.csv", cameras, out, "A", motion_params)
    assert where in str(error.value) and message in str(error.value), str(error.value)
    assert not out.exists()


def test_track_times_in_ms_are_refused(good_raw, tmp_path, motion_params):
    csv_path = _corrupt(good_raw, tmp_path, _times_in_ms)
    with pytest.raises(
        InputError,
        match=(
            r"case_A.csv: time_s: the apex marker's frames span 0-1000 s, the cycle is 1 s .*times "
            r"in ms\?"
        ),
    ):
        run_fit_apex_motion(
            csv_path, tmp_path / "markers" / "cameras.yaml", tmp_path / "out.h5", "A", motion_params
        )


def test_a_grid_step_longer_than_the_cycle_is_refused(good_raw, tmp_path, motion_params):
    with pytest.raises(
        InputError, match=r"motion.grid_step_s: 2 s resolves the 1 s cycle in fewer than 10 steps"
    ):
        run_fit_apex_motion(
            good_raw / "case_A.csv",
            good_raw / "cameras.yaml",
            tmp_path / "out.h5",
            "A",
            {**motion_params, "grid_step_s": 2.0},
        )
