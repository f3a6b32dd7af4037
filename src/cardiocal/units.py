"""Units in the stage's sentences: the stores write a dimensionless quantity's units as ``"1"``
(the UDUNITS convention), which a sentence leaves out."""

from __future__ import annotations


def unit_suffix(units: str) -> str:
    """``" <units>"`` to follow a number in a sentence, or nothing for a dimensionless one."""
    return "" if units == "1" else f" {units}"
