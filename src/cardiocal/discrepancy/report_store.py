"""The discrepancy stage's result (``results/discrepancy/<family>.json``): the one module that
writes and reads it, for every family (phantom, fibre, 0D ventricle).

Every family writes the keys of :meth:`cardiocal.discrepancy.selection.Analysis.as_dict` plus a
``sentence`` in words, and keys of its own (the phantom's ``fe_runs``, the fibre's ``twitches``,
the ventricle's ``windows``). :data:`SCHEMA` states the shared keys the report and the figures
read; the writer refuses a payload that breaks it (a defect of the stage, not of the data) and
the reader names the first key a damaged or foreign file gets wrong, in one line.
"""

from __future__ import annotations

from typing import Any

from cardiocal.io.json_store import JsonStore

LAYOUT = "cardiocal.discrepancy/2"

_NUMBER = {"type": "number"}
_NUMBER_OR_NULL = {"type": ["number", "null"]}
_INTERVAL = {"type": "array", "items": _NUMBER, "minItems": 2, "maxItems": 2}
_INTERVAL_OR_NULL = {"oneOf": [{"type": "null"}, _INTERVAL]}
_DIAGNOSTICS = {
    "type": "object",
    "required": ["n_points", "n_parameters", "reduced_chi2", "misfit_exceeds_noise"],
    "properties": {
        "n_points": {"type": "integer", "minimum": 1},
        "n_parameters": {"type": "integer", "minimum": 0},
        "reduced_chi2": _NUMBER,
        "misfit_exceeds_noise": {"type": "boolean"},
    },
}
_PARAMETER = {
    "type": "object",
    "required": ["name", "value", "standard_error", "units"],
    "properties": {
        "name": {"type": "string"},
        "value": _NUMBER,
        "units": {"type": "string"},
        "ci95": _INTERVAL_OR_NULL,
    },
}
#: the keys every family's result shares (the report's front page, its captions and figures)
SCHEMA: dict[str, Any] = {
    "type": "object",
    "required": [
        "verdict",
        "cause",
        "sentence",
        "ranking",
        "baseline_heldout_rmse",
        "extended_heldout_rmse",
        "remaining_misfit",
        "explained_fraction",
        "gain_percent",
        "gain_ci95",
        "extension_parameters",
        "uncertainty_method",
        "baseline_parameters",
        "diagnostics_before",
        "diagnostics_after",
        "discovery",
    ],
    "properties": {
        "verdict": {"enum": ["none", "named", "partial", "unexplained"]},
        "cause": {"type": ["string", "null"]},
        "sentence": {"type": "string", "minLength": 1},
        "ranking": {
            "type": "array",
            "minItems": 1,
            "items": {
                "type": "object",
                "required": ["name", "fitted"],
                "properties": {
                    "name": {"type": "string"},
                    "fitted": {"type": "boolean"},
                    "score_p_value": {"type": ["number", "null"], "minimum": 0, "maximum": 1},
                    "lrt_p_value": {"type": ["number", "null"], "minimum": 0, "maximum": 1},
                    "heldout_gain_percent": _NUMBER_OR_NULL,
                    "explained_fraction": _NUMBER_OR_NULL,
                    "parameters": {"type": "array", "items": _PARAMETER},
                },
                # a candidate (not the baseline) has its score test, and if fitted its LRT and gain
                "if": {"properties": {"name": {"not": {"const": "baseline"}}}},
                "then": {
                    "required": ["score_p_value"],
                    "if": {"properties": {"fitted": {"const": True}}},
                    "then": {"required": ["lrt_p_value", "heldout_gain_percent"]},
                },
            },
        },
        "baseline_heldout_rmse": _NUMBER,
        "extended_heldout_rmse": _NUMBER_OR_NULL,
        "remaining_misfit": {
            "type": "object",
            "required": ["p_value", "tolerance", "within_noise"],
            "properties": {
                "p_value": {"type": "number", "minimum": 0, "maximum": 1},
                "tolerance": {"type": "number", "minimum": 0},
                "within_noise": {"type": "boolean"},
            },
        },
        "explained_fraction": _NUMBER_OR_NULL,
        "gain_percent": _NUMBER_OR_NULL,
        "gain_ci95": _INTERVAL_OR_NULL,
        "extension_parameters": {"type": "array", "items": _PARAMETER},
        "uncertainty_method": {"type": ["string", "null"]},
        "baseline_parameters": {"type": "array", "items": _PARAMETER},
        "diagnostics_before": _DIAGNOSTICS,
        "diagnostics_after": {"oneOf": [{"type": "null"}, _DIAGNOSTICS]},
        "discovery": {
            "oneOf": [
                {"type": "null"},
                {
                    "type": "object",
                    "required": ["label", "heldout_gain_percent", "terms"],
                    "properties": {
                        "label": {"type": "string"},
                        "heldout_gain_percent": _NUMBER_OR_NULL,
                        "terms": {
                            "type": "array",
                            "items": {
                                "type": "object",
                                "required": [
                                    "description",
                                    "coefficient",
                                    "units",
                                    "ci95",
                                    "selection_frequency",
                                ],
                                "properties": {
                                    "description": {"type": "string"},
                                    "coefficient": _NUMBER,
                                    "units": {"type": "string"},
                                    "ci95": _INTERVAL,
                                    "selection_frequency": {
                                        "type": "number",
                                        "minimum": 0,
                                        "maximum": 1,
                                    },
                                },
                            },
                        },
                    },
                },
            ]
        },
    },
    "if": {"properties": {"verdict": {"enum": ["named", "partial"]}}},
    "then": {"properties": {"cause": {"type": "string"}, "diagnostics_after": {"type": "object"}}},
}


_STORE = JsonStore("discrepancy result", LAYOUT, SCHEMA)
#: write a family's result (refused, with nothing written, if it breaks :data:`SCHEMA`)
write_discrepancy = _STORE.write
#: a family's result, checked: its layout, then :data:`SCHEMA` (one line naming the key)
read_discrepancy = _STORE.read
