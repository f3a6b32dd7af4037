"""Readers name what is wrong with a file's bytes: encodings, folders, shifted rows.

A byte-order mark (Excel's "CSV UTF-8") is accepted; other non-UTF-8 text (a Latin-1 degree sign)
is one line naming the file and the offending byte; a folder where a file belongs is named as a
folder, not "file not found"; a row with more fields than the header (a decimal comma, a shifted
row) is named with its line instead of being read silently.
"""

from __future__ import annotations

import pytest

from cardiocal.errors import InputError
from cardiocal.io import read_csv_columns, read_yaml

TABLE = "time_s,force_mn\n0.0,1.5\n0.001,1.6\n"


def test_a_byte_order_mark_is_accepted(tmp_path):
    csv_path, yaml_path = tmp_path / "t.csv", tmp_path / "s.yaml"
    csv_path.write_bytes(b"\xef\xbb\xbf" + TABLE.encode())
    yaml_path.write_bytes(b"\xef\xbb\xbflength_mm: 5.0\n")
    assert read_csv_columns(csv_path, ["time_s", "force_mn"])["force_mn"].tolist() == [1.5, 1.6]
    assert read_yaml(yaml_path) == {"length_mm": 5.0}


@pytest.mark.parametrize("reader", [lambda p: read_csv_columns(p, ["time_s"]), read_yaml])
def test_latin1_text_is_named(tmp_path, reader):
    path = tmp_path / "bad.txt"
    path.write_bytes("time_s,force_mn\n# 25 \u00b0C\n".encode("latin-1"))
    with pytest.raises(
        InputError, match=r"bad.txt: not UTF-8 text \(byte 0xb0 at offset 21\); save it as UTF-8$"
    ):
        reader(path)


@pytest.mark.parametrize("reader", [lambda p: read_csv_columns(p, ["time_s"]), read_yaml])
def test_a_folder_is_named_as_a_folder(tmp_path, reader):
    with pytest.raises(InputError, match=r": a folder, where a file is expected$"):
        reader(tmp_path)


def test_a_row_with_surplus_fields_is_named(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text("time_s,force_mn\n0.0,1.5\n0.001,1,6\n")  # a decimal comma
    with pytest.raises(InputError, match=r"t.csv: line 3: 3 fields, the header has 2$"):
        read_csv_columns(path, ["time_s", "force_mn"])
