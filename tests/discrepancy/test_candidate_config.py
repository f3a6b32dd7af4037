"""Bad input: the candidate lists of the discrepancy stage (config ``discrepancy_*.candidates``).

An unknown candidate name or an empty list is a one-line error naming the config key, raised when
the workflow parses its config, before any job runs (nothing is written:
tests/workflow/test_dag.py).
"""

from __future__ import annotations

import pytest

from cardiocal.discrepancy import check_candidates
from cardiocal.discrepancy.fiber import FiberDiscrepancySettings
from cardiocal.errors import InputError


@pytest.mark.parametrize(
    ("family", "names", "key"),
    [
        (
            "discrepancy_fiber",
            ["transducer_lag", "transducer_delay"],
            "discrepancy_fiber.candidates",
        ),
        ("discrepancy_fiber", [], "discrepancy_fiber.candidates"),
        (
            "discrepancy_phantom",
            ["base_compliance", "base_complience"],
            "discrepancy_phantom.candidates",
        ),
        ("discrepancy_phantom", [], "discrepancy_phantom.candidates"),
    ],
)
def test_unknown_or_empty_candidate_list_names_the_key(config, family, names, key):
    bad = {**config, family: {**config[family], "candidates": names}}
    with pytest.raises(InputError) as error:
        check_candidates(bad, "my.yaml")
    message = str(error.value)
    assert "\n" not in message and message.startswith(f"my.yaml: {key}: ")


def test_a_subset_of_candidates_is_analysed(config):
    section = {**config["discrepancy_fiber"], "candidates": ["transducer_lag"]}
    assert FiberDiscrepancySettings.from_config(section).candidates == ("transducer_lag",)
