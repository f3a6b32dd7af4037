"""What the simulation gets wrong, why, and how much an extension gains (one method
for every model).

``candidates``: named nested extensions; ``residuals``: residual structure against the noise;
``selection``: score, fit, test, held-out prediction and gain (:func:`analyse`); ``verdict``: the
held-out misfit test and the four verdicts (none, named, partial, unexplained); ``discovery``: a
sparse correction from a library of terms when no candidate explains the misfit.
"""

from collections.abc import Mapping
from typing import Any

from cardiocal.discrepancy.candidates import Candidate, Parameter, registry
from cardiocal.discrepancy.residuals import (
    ResidualDiagnostics,
    diagnose,
    second_difference_noise_sd,
)
from cardiocal.discrepancy.selection import (
    Analysis,
    DiscrepancyProblem,
    Fit,
    Settings,
    analyse,
    fit,
    score_test,
)


def check_candidates(config: Mapping[str, Any], source: str | None = None) -> None:
    """The candidate lists of the three families (config ``discrepancy_fiber.candidates``,
    ``discrepancy_phantom.candidates``, ``discrepancy_cavity0d``, with its base parameters): an
    unknown name or an empty list raises a one-line :class:`~cardiocal.errors.InputError`
    naming the key."""
    from cardiocal.discrepancy.cavity0d import CavityDiscrepancySettings
    from cardiocal.discrepancy.fiber import fiber_candidates
    from cardiocal.discrepancy.phantom import phantom_candidates

    fiber_candidates(source=source, names=config["discrepancy_fiber"]["candidates"])
    phantom_candidates(config["discrepancy_phantom"]["candidates"], source)
    CavityDiscrepancySettings.from_config(
        config["discrepancy_cavity0d"], config["cavity0d"], source
    )


__all__ = [
    "Analysis",
    "check_candidates",
    "Candidate",
    "DiscrepancyProblem",
    "Fit",
    "Parameter",
    "ResidualDiagnostics",
    "Settings",
    "analyse",
    "diagnose",
    "fit",
    "registry",
    "score_test",
    "second_difference_noise_sd",
]
