"""A workflow script's errors on the console: a project error as its one line, anything else as one
line naming the log that holds its traceback (cardiocal.io.scriptlog)."""

from __future__ import annotations

import subprocess
import sys

import pytest

SCRIPT = """
from cardiocal.errors import InputError
from cardiocal.io.scriptlog import log_to
log = log_to({log!r})
log.info("reading")
{raise_}
"""


@pytest.mark.parametrize(
    ("raise_", "console_line", "in_log"),
    [
        (
            'raise InputError("data/raw/x.csv", "force_mn", "not a number at line 6")',
            "cardiocal: data/raw/x.csv: force_mn: not a number at line 6",
            "not a number at line 6",
        ),
        (
            '{}["missing"]',
            "cardiocal: unexpected KeyError: 'missing' (traceback in",
            "Traceback (most recent call last)",
        ),
    ],
)
def test_a_script_error_reaches_the_console_as_one_line(tmp_path, raise_, console_line, in_log):
    log = tmp_path / "rule.log"
    run = subprocess.run(
        [sys.executable, "-c", SCRIPT.format(log=str(log), raise_=raise_)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert run.returncode == 1
    assert run.stderr.splitlines() == [
        line for line in run.stderr.splitlines() if line.startswith("cardiocal: ")
    ]
    assert len(run.stderr.splitlines()) == 1 and run.stderr.startswith(console_line), run.stderr
    text = log.read_text()
    assert "reading" in text and in_log in text
    assert ("Traceback" in text) == ("unexpected" in console_line)
