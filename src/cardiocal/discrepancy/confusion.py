"""Seeded hidden-effect cases of a family, tabulated: one row a case and the confusion matrix.

A case row (written by each family's checker: :func:`cardiocal.synth.papillary_effects.check_hidden_case`,
:func:`cardiocal.synth.phantom_effects.check_hidden_case`) holds ``seed``, ``hidden`` and ``named``
(a candidate name or ``"none"``), ``truth`` (the hidden value), ``failures`` (one line a failed
check of issue 9), and, when an extension was fitted, ``value`` +- ``se`` (the recovered parameter
and its standard error), ``gain`` and ``gain_ci95`` (held-out gain, percent).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np


def confusion_matrix(rows: Sequence[dict[str, Any]], labels: Sequence[str]) -> dict[str, Any]:
    """Counts of hidden (rows) against named (columns) causes; a named label outside ``labels``
    (e.g. ``"error"`` for a case whose run raised) gets a column of its own."""
    columns = list(labels) + sorted({row["named"] for row in rows} - set(labels))
    counts = np.zeros((len(labels), len(columns)), dtype=int)
    for row in rows:
        counts[list(labels).index(row["hidden"]), columns.index(row["named"])] += 1
    return {"labels": list(labels), "columns": columns, "counts": counts.tolist()}


def format_case(row: dict[str, Any]) -> str:
    """One line of a case: hidden, named, recovered parameter against the truth, gain, verdict."""
    extra = f" {row['value']:.5g} +- {row['se']:.2g} (truth {row['truth']:.5g}), gain {row['gain']:.0f} % [{row['gain_ci95'][0]:.0f}, {row['gain_ci95'][1]:.0f}]" if "value" in row else ""
    verdict = "FAIL " + "; ".join(row["failures"]) if row["failures"] else "ok"
    return f"seed {row['seed']:3d}: hidden {row['hidden']:29s} named {row['named']:29s}{extra} {verdict}"


def format_confusion(matrix: dict[str, Any]) -> str:
    """The matrix of :func:`confusion_matrix` as text: rows hidden, columns named (numbered as the
    rows; extra columns, such as ``error``, by name)."""
    labels, columns = matrix["labels"], matrix["columns"]
    width = max(len(name) for name in labels) + 3
    heads = [f"{k + 1:4d}" if k < len(labels) else f" {name}" for k, name in enumerate(columns)]
    lines = ["hidden \\ named".ljust(width) + "".join(heads)]
    lines += [f"{k + 1} {name}".ljust(width) + "".join(f"{c:{len(h)}d}" for c, h in zip(counts, heads)) for k, (name, counts) in enumerate(zip(labels, matrix["counts"]))]
    return "\n".join(lines)
