"""NaN and infinity in a YAML file or the config are refused with the key named (JSON-schema
bounds such as exclusiveMinimum never fail on NaN)."""

from __future__ import annotations

import pytest

from cardiocal.calibrate.papillary_data import read_papillary
from cardiocal.errors import InputError
from cardiocal.io import read_yaml, require_finite


@pytest.mark.parametrize(
    ("document", "where", "shown"),
    [
        ({"a": {"b": [1.0, float("nan")]}}, "a.b[1]", "nan"),
        ({"radius_mm": float("inf")}, "radius_mm", "inf"),
        ([float("-inf")], "[0]", "-inf"),
    ],
)
def test_the_first_non_finite_number_is_named_by_its_key(document, where, shown):
    with pytest.raises(InputError) as error:
        require_finite(document, "config/config.yaml")
    assert str(error.value) == f"config/config.yaml: {where}: not a finite number: {shown}"


def test_finite_documents_and_other_values_pass():
    require_finite({"a": [1, 2.5, None, "x", True], "b": {"c": -1e300}}, "f.yaml")


def test_a_reader_refuses_a_nan_before_its_schema(tmp_path):
    specimen = tmp_path / "specimen.yaml"
    specimen.write_text("length_mm: 5.0\nradius_mm: .nan\ntemperature_c: 25.0\n")
    with pytest.raises(InputError, match=r"specimen.yaml: radius_mm: not a finite number: nan$"):
        read_yaml(specimen)
    twitches = tmp_path / "twitches.csv"
    twitches.write_text(
        "preload_mn,afterload_mn,time_s,length_mm,force_mn\n10.0,,0.0,5.0,9.8\n10.0,,0.001,5.0,9.8\n"
    )
    with pytest.raises(InputError, match="radius_mm: not a finite number"):
        read_papillary(twitches, specimen)


def test_a_result_json_with_a_nan_law_is_named(tmp_path):
    """A calibration whose law holds a NaN (a fit gone wrong upstream) is refused where it is
    read."""
    from cardiocal.io import read_json

    path = tmp_path / "calibration.json"
    path.write_text('{"law": {"series": {"Es_pa": NaN}}, "residual_sd": NaN}')
    with pytest.raises(
        InputError, match=r"calibration.json: law.series.Es_pa: not a finite number: nan"
    ):
        read_json(path, finite=["law"])
    assert read_json(path)["law"]["series"]["Es_pa"] != 0  # without the check: read as it is
    path.write_text('{"law": ')
    with pytest.raises(InputError, match=r"calibration.json: not valid JSON"):
        read_json(path)
