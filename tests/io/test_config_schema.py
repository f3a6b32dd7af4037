"""The config schema is strict: a misspelt key is an error naming it, before any work.

Every object of workflow/schemas/config.schema.yaml says ``additionalProperties: false``, so a key
the workflow does not read (a typo, whose value would silently have no effect) is refused with one
line naming the dotted key and the closest known one. The shipped config and its overlays (the paper
preset, the workflow tests' cheap config) validate.
"""

from __future__ import annotations

import copy
from pathlib import Path

import pytest
import yaml
from snakemake.utils import update_config

from cardiocal.errors import InputError
from cardiocal.io import check_config, schema_error

REPO = Path(__file__).resolve().parents[2]
SCHEMA = REPO / "workflow" / "schemas" / "config.schema.yaml"


def merged(base: dict, overlay: dict) -> dict:
    """``base`` with a ``--configfile`` overlay merged over it by Snakemake's own merge."""
    out = copy.deepcopy(base)
    update_config(out, overlay)
    return out


@pytest.fixture(scope="module")
def shipped() -> dict:
    return yaml.safe_load((REPO / "config" / "config.yaml").read_text())


@pytest.mark.parametrize(
    "overlay",
    [
        None,
        "config/presets/paper.yaml",
        "config/presets/strain_witness.yaml",
        "tests/workflow/cheap_config.yaml",
    ],
)
def test_the_shipped_configs_validate(shipped, overlay):
    config = (
        shipped
        if overlay is None
        else merged(shipped, yaml.safe_load((REPO / overlay).read_text()))
    )
    check_config(config, SCHEMA, ["config/config.yaml"])


def test_every_object_with_properties_is_closed():
    def open_objects(node, where="schema"):
        if isinstance(node, dict):
            if "properties" in node and "additionalProperties" not in node:
                yield where
            for key, value in node.items():
                yield from open_objects(value, f"{where}.{key}")
        elif isinstance(node, list):
            for index, value in enumerate(node):
                yield from open_objects(value, f"{where}[{index}]")

    assert list(open_objects(yaml.safe_load(SCHEMA.read_text()))) == []


@pytest.mark.parametrize(
    ("overlay", "line"),
    [
        (
            {"discrepancy_fiber": {"max_nfevv": 3}},
            "discrepancy_fiber.max_nfevv: unknown key (did you mean 'max_nfev'?)",
        ),
        (
            {"discrepancy_fibre": {"max_nfev": 3}},
            "discrepancy_fibre: unknown key (did you mean 'discrepancy_fiber'?)",
        ),
        (
            {"motion": {"spline": {"tukey": 4.0}}},
            "motion.spline.tukey: unknown key (did you mean 'tukey_c'?)",
        ),
        (
            {"cases": {"A": {"marker": "markers/case_A.csv"}}},
            "cases.A.marker: unknown key (did you mean 'markers'?)",
        ),
        (
            {"cases": {"case A": {"markers": "markers/case_A.csv"}}},
            "cases: 'case A' does not match",
        ),
    ],
)
def test_a_misspelt_key_is_named_with_the_closest_known_one(shipped, overlay, line):
    error = schema_error(
        merged(shipped, overlay),
        yaml.safe_load(SCHEMA.read_text()),
        "config/config.yaml + mine.yaml",
    )
    assert isinstance(error, InputError)
    assert str(error).startswith(f"config/config.yaml + mine.yaml: {line}"), str(error)
    assert "\n" not in str(error)


def test_the_error_names_the_file_the_value_came_from(shipped, tmp_path):
    """A config error names the overlay when the overlay set the value, and the shipped
    config/config.yaml for a key no overlay sets."""
    overlay = tmp_path / "mine.yaml"
    overlay.write_text("fiber:\n  time_step_s: -0.001\n")
    changed = merged(shipped, yaml.safe_load(overlay.read_text()))
    with pytest.raises(InputError) as error:
        check_config(changed, SCHEMA, [REPO / "config" / "config.yaml", overlay])
    assert str(error.value).startswith(f"{overlay}: fiber.time_step_s: "), str(error.value)
    changed["motion"]["spline"]["tukey_c"] = float(
        "nan"
    )  # set in no file: the shipped one defines the key
    changed["fiber"]["time_step_s"] = 1e-3
    with pytest.raises(InputError) as error:
        check_config(changed, SCHEMA, [REPO / "config" / "config.yaml", overlay])
    assert str(error.value).startswith(
        f"{REPO / 'config' / 'config.yaml'}: motion.spline.tukey_c: not a finite number"
    ), str(error.value)
