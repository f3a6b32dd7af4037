"""Candidate model extensions: nested, named, with parameters whose zero value is the baseline.

A candidate is a hypothesis about what the baseline model leaves out ("the base plane is not
fixed", "relaxation depends on the preload"). It adds one or two parameters; setting them to zero
gives back the baseline exactly, so baseline and extension are nested and a likelihood-ratio test
applies. A model family (the phantom FE, the 1D fibre) interprets a candidate's parameters in its
simulator; adding a candidate is adding one :class:`Candidate` to the family's registry.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Parameter:
    """A fitted parameter: name, units, bounds and starting value (0 is the baseline for extensions).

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
