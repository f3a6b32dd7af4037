"""The marker comparison of one case (``results/compare/markers_case_<X>.json``, Zhu 2014 Fig 5):
the one module that writes and reads it.

    rmse_mm, max_error_mm      {"marker<id>": {"v": mm, "w": mm}}  offset-free residual
    w_peak_error_mm            {"marker<id>": mm}  mean model - measured w over the peak window
    w_peak_underestimate_mm    {"marker<id>": mm}  the same, > 0 when the model's |w| is smaller
    volume_change_percent      {"lv" | "rv": {"min": %, "max": %}}  (Zhu 2014 eq. 13)
    meta                       provenance (cardiocal.io.Meta) and ``layout`` = :data:`LAYOUT`

(:func:`cardiocal.phantom.compare.marker_metrics`). The front page, the captions and the phantom
discrepancy read it.
"""

from __future__ import annotations

from typing import Any

from cardiocal.io.json_store import JsonStore

LAYOUT = "cardiocal.marker_comparison/2"

_PER_MARKER = {
    "type": "object",
    "minProperties": 1,
    "propertyNames": {"pattern": "^marker[0-9]+$"},
    "additionalProperties": {"type": "number"},
}
_PER_COMPONENT = {
    **_PER_MARKER,
    "additionalProperties": {
        "type": "object",
        "required": ["v", "w"],
        "additionalProperties": {"type": "number", "minimum": 0},
    },
}
_RANGE = {
    "type": "object",
    "required": ["min", "max"],
    "properties": {"min": {"type": "number"}, "max": {"type": "number"}},
}
SCHEMA: dict[str, Any] = {
    "type": "object",
    "required": [
        "rmse_mm",
        "max_error_mm",
        "w_peak_error_mm",
        "w_peak_underestimate_mm",
        "volume_change_percent",
    ],
    "properties": {
        "rmse_mm": _PER_COMPONENT,
        "max_error_mm": _PER_COMPONENT,
        "w_peak_error_mm": _PER_MARKER,
        "w_peak_underestimate_mm": _PER_MARKER,
        "volume_change_percent": {
            "type": "object",
            "required": ["lv"],
            "additionalProperties": _RANGE,
        },
    },
}


_STORE = JsonStore("marker comparison", LAYOUT, SCHEMA, finite=tuple(SCHEMA["required"]))
#: write one case's comparison (refused, with nothing written, if it breaks :data:`SCHEMA`)
write_marker_comparison = _STORE.write
#: one case's comparison, checked (layout, finite numbers, :data:`SCHEMA`)
read_marker_comparison = _STORE.read
