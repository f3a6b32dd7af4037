"""Candidate model extensions: nested, named, with parameters whose zero value is the baseline.

A candidate is a hypothesis about what the baseline model leaves out ("the base plane is not
fixed", "relaxation depends on the preload"). It adds one or two parameters; setting them to zero
gives back the baseline exactly, so baseline and extension are nested and a likelihood-ratio test
applies. A model family (the phantom FE, the 1D fibre) interprets a candidate's parameters in its
simulator; adding a candidate is adding one :class:`Candidate` to the family's registry.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from cardiocal.errors import InputError


@dataclass(frozen=True)
class Parameter:
    """A fitted parameter: name, units, bounds and starting value (0 is the baseline
    for extensions).

    ``typical`` is the magnitude used to scale the least-squares problem and finite differences.
    """

    name: str
    units: str
    lower: float
    upper: float
    initial: float = 0.0
    typical: float = 1.0


@dataclass(frozen=True)
class Candidate:
    """One candidate extension. ``meaning`` states the physics in a sentence a reader can quote."""

    name: str
    meaning: str
    parameters: tuple[Parameter, ...]

    @property
    def size(self) -> int:
        return len(self.parameters)


def registry(*candidates: Candidate) -> dict[str, Candidate]:
    """A name -> candidate mapping; names must be unique."""
    names = [c.name for c in candidates]
    if len(set(names)) != len(names):
        raise ValueError(f"duplicate candidate names in {names}")
    return {c.name: c for c in candidates}


def candidate_limits(
    defaults: Mapping[str, tuple[float, float]],
    bounds: Mapping[str, Sequence[float]] | None,
    names: Sequence[str] | None,
    key: str,
    source: str | None = None,
) -> dict[str, tuple[float, float]]:
    """The bounds of each candidate's first parameter: ``defaults`` overridden by ``bounds``
    (config ``<key>.candidate_bounds``), after checking the candidate list ``names`` (config
    ``<key>.candidates``; None: every default). An unknown or repeated name, an empty list and
    bounds that do not hold 0 (the baseline) raise a one-line :class:`InputError` naming the key."""
    bounds = dict(bounds or {})
    if names is not None:
        names = list(names)
        if not names or len(set(names)) != len(names) or set(names) - set(defaults):
            raise InputError(
                source,
                f"{key}.candidates",
                "expected a non-empty list of distinct names "
                f"among {sorted(defaults)}, got {names}",
            )
    unknown = sorted(set(bounds) - set(defaults))
    if unknown:
        raise InputError(
            source,
            f"{key}.candidate_bounds",
            f"unknown candidate(s) {unknown}; known: {sorted(defaults)}",
        )
    limits = {}
    for name, default in defaults.items():
        low, high = (float(v) for v in bounds.get(name, default))
        if not low <= 0.0 <= high or low == high:
            raise InputError(
                source,
                f"{key}.candidate_bounds.{name}",
                f"bounds must contain 0 (the baseline), got [{low}, {high}]",
            )
        limits[name] = (low, high)
    return limits
