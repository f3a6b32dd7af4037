"""Named access to the parameters of a :class:`~cardiocal.muscle.laws.MuscleLaw` tree, and batches.

A parameter is named by its path in the dataclass tree: ``"passive.C0_pa"``,
``"activation.k_atp_per_s"``; a knot value of a curve by ``"crossbridge.n0[2]"``. A value may be a
float or an array with one entry per batch member, so one simulation evaluates many parameter sets.
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Mapping
from typing import Any

import numpy as np

from cardiocal.muscle.curves import PiecewiseLinear

_NAME = re.compile(r"^([A-Za-z_][\w.]*?)(?:\[(\d+)\])?$")


def _parse(name: str) -> tuple[list[str], int | None]:
    match = _NAME.match(name)
    if not match:
        raise KeyError(f"not a parameter name: {name!r}")
    return match.group(1).split("."), None if match.group(2) is None else int(match.group(2))


def get_parameter(tree: Any, name: str) -> Any:
    """The value of the parameter ``name`` (a float, a per-batch array, or a curve knot)."""
    path, knot = _parse(name)
    node = tree
    for part in path:
        if not dataclasses.is_dataclass(node) or not hasattr(node, part):
            raise KeyError(f"no parameter {name!r}")
        node = getattr(node, part)
    if knot is None:
        return node
    if not isinstance(node, PiecewiseLinear) or knot >= len(node.strain):
        raise KeyError(f"no parameter {name!r}")
    return node.value[..., knot]


def with_parameters(tree: Any, values: Mapping[str, Any]) -> Any:
    """A copy of ``tree`` with the named parameters replaced (scalars or per-batch arrays)."""
    for name, value in values.items():
        path, knot = _parse(name)
        tree = _replace(tree, path, knot, value, name)
    return tree


def _replace(node: Any, path: list[str], knot: int | None, value: Any, name: str) -> Any:
    if not dataclasses.is_dataclass(node) or not hasattr(node, path[0]):
        raise KeyError(f"no parameter {name!r}")
    child = getattr(node, path[0])
    if len(path) > 1:
        return dataclasses.replace(node, **{path[0]: _replace(child, path[1:], knot, value, name)})  # type: ignore[type-var]  # not a class
    if knot is None:
        return dataclasses.replace(node, **{path[0]: value})  # type: ignore[type-var]  # not a class
    if not isinstance(child, PiecewiseLinear) or knot >= len(child.strain):
        raise KeyError(f"no parameter {name!r}")
    value = np.asarray(value, dtype=float)
    knots = child.value
    if value.ndim == 1 and knots.ndim == 1:
        knots = np.broadcast_to(knots, (value.size, knots.size))
    knots = np.array(knots, dtype=float)
    knots[..., knot] = value
    return dataclasses.replace(node, **{path[0]: child.with_values(knots)})  # type: ignore[type-var]  # not a class


def take(tree: Any, members: np.ndarray) -> Any:
    """The tree restricted to batch rows ``members``: per-batch arrays are indexed, floats shared.

    A curve is batched when its knot values are two-dimensional (batch, knot).
    """
    if isinstance(tree, PiecewiseLinear):
        return tree.with_values(tree.value[members]) if tree.value.ndim == 2 else tree
    if dataclasses.is_dataclass(tree):
        changes = {}
        for item in dataclasses.fields(tree):
            value = getattr(tree, item.name)
            new = take(value, members)
            if new is not value:
                changes[item.name] = new
        return dataclasses.replace(tree, **changes) if changes else tree  # type: ignore[type-var]  # not a class
    if isinstance(tree, np.ndarray) and tree.ndim >= 1:
        return tree[members]
    return tree
