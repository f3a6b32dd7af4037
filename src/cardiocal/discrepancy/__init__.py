"""What the simulation gets wrong, why, and how much an extension gains (one method for every model).

``candidates``: named nested extensions; ``residuals``: residual structure against the noise;
``selection``: score, fit, test, held-out prediction and gain (:func:`analyse`).
"""

from cardiocal.discrepancy.candidates import Candidate, Parameter, registry
from cardiocal.discrepancy.residuals import ResidualDiagnostics, diagnose, second_difference_noise_sd
from cardiocal.discrepancy.selection import Analysis, DiscrepancyProblem, Fit, Settings, analyse, fit, score_test

__all__ = [
    "Analysis",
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
