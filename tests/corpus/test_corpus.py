"""Every malformed input of the corpus (tests/corpus/cases.py) gives one line naming its file and
field, and leaves the earlier result at its output path as it was."""

from __future__ import annotations

import pytest

from .cases import CASES, PREVIOUS_RESULT, run_case


def test_the_corpus_is_large_and_covers_every_format():
    assert len(CASES) >= 60
    assert {case.fmt for case in CASES} == {
        "marker tracks",
        "camera model",
        "papillary twitches",
        "papillary specimen",
        "MRI stack",
        "tagged series",
        "tagged sectors",
        "PV loop",
        "PV subject",
        "config",
    }


@pytest.mark.parametrize("case", CASES, ids=[f"{c.fmt}: {c.what}" for c in CASES])
def test_a_malformed_input_is_one_line_naming_file_and_field(case, config, tmp_path):
    line, outputs = run_case(case, tmp_path, config)
    assert "\n" not in line
    named = line.split(": ")
    assert (
        (named[0] == case.file) if case.fmt == "config" else named[0].endswith(f"/{case.file}")
    ), line
    if case.field is not None:
        assert named[1] == case.field, line
    assert all(
        path.read_bytes() == PREVIOUS_RESULT and not list(path.parent.glob(path.name + ".*tmp"))
        for path in outputs
    ), line
