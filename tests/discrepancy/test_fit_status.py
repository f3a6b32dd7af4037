"""A fit says how it ended: stopped at its evaluation cap, or with a parameter on a bound.

On the straight line y = 1 + 0.5 x of tests/discrepancy/test_parameter_error.py: the unrestricted
fit converges inside its bounds; one evaluation is not enough to converge; a slope bounded above
by 0.2, below the truth, ends on that bound. The status reaches the analysis JSON and the log;
the calibration's fits (cardiocal.calibrate.lsq) report the same in calibration.json's `stages`.
A fit held on its bound keeps the information its data carry (its stated interval needs it).
"""

from __future__ import annotations

import logging

import numpy as np

from cardiocal.discrepancy import Parameter, Settings
from cardiocal.discrepancy.selection import ProblemDefaults, analyse, fit

from .test_parameter_error import LineProblem


class BoundedSlope(LineProblem):
    base_parameters = (
        Parameter("a", "1", -10.0, 10.0, 0.0, 1.0),
        Parameter("b", "1", -10.0, 0.2, 0.0, 1.0),
    )


def test_a_converged_fit_inside_its_bounds():
    problem = LineProblem(0)
    status = fit(problem, None, problem.conditions, Settings(tolerance=1e-10)).status()
    assert status["converged"] and status["at_bounds"] == [] and status["in_words"] == "converged"


def test_a_fit_stopped_at_its_cap_says_so():
    problem = LineProblem(0)
    status = fit(problem, None, problem.conditions, Settings(tolerance=1e-14, max_nfev=1)).status()
    assert not status["converged"] and status["evaluations"] == 1
    assert status["in_words"].startswith("stopped at its cap of 1 evaluations")


def test_a_parameter_on_its_bound_is_named_in_the_json_and_the_log(caplog):
    problem = BoundedSlope(0)
    with caplog.at_level(logging.WARNING, logger="cardiocal"):
        result = analyse(problem, Settings(tolerance=1e-10, bootstrap_samples=100)).as_dict()
    assert result["baseline_fit"]["at_bounds"] == ["b"]
    assert "with b on a bound" in result["baseline_fit"]["in_words"]
    assert any(
        "baseline fit converged, with b on a bound" in record.getMessage()
        for record in caplog.records
    )


def test_the_calibration_fit_says_how_it_ended():
    """The calibration's bounded least squares (cardiocal.calibrate.lsq) on the same line: batched
    residuals, a slope bounded below the truth, and a cap of one Jacobian."""
    import numpy as np

    from cardiocal.calibrate.lsq import fit as calibration_fit

    x = np.linspace(0.0, 2.0, 40)
    y = 1.0 + 0.5 * x + np.random.default_rng(0).normal(0.0, 0.1, x.size)

    def residuals(X):
        return X[:, :1] + X[:, 1:2] * x[None, :] - y[None, :]

    free = calibration_fit(residuals, ("a", "b"), (0.5, 0.1), (-10.0, -10.0), (10.0, 10.0)).ending()
    assert free == {
        "converged": True,
        "jacobians": free["jacobians"],
        "at_bounds": [],
        "in_words": "converged",
    }
    bounded = calibration_fit(
        residuals, ("a", "b"), (0.5, 0.1), (-10.0, -10.0), (10.0, 0.2)
    ).ending()
    assert bounded["at_bounds"] == ["b"] and bounded["in_words"] == "converged, with b on a bound"
    capped = calibration_fit(
        residuals, ("a", "b"), (0.5, 0.1), (-10.0, -10.0), (10.0, 10.0), max_iterations=1
    ).ending()
    assert not capped["converged"] and capped["in_words"].startswith("stopped at its cap")


LINE_X, LINE_NOISE = np.sin(np.linspace(0.3, 3.0, 50)), 0.1


class _Line(ProblemDefaults):
    """A one-parameter family y = theta x with theta >= 0, the data pulling theta below its
    bound."""

    base_parameters = ()
    nuisance_parameters = 0
    conditions = ("c",)
    folds = ((("c",), ("c",)),)
    noise_sd = {"c/s": LINE_NOISE}

    def __init__(self):
        from cardiocal.discrepancy.candidates import Candidate, Parameter

        self.candidate = Candidate(
            "slope", "a slope", (Parameter("theta", "1", 0.0, 10.0, 0.0, 1.0),)
        )
        self.candidates = {"slope": self.candidate}
        self.y = -0.5 * LINE_X + np.random.default_rng(0).normal(0.0, LINE_NOISE, LINE_X.size)

    def witness(self, series: str) -> str:
        return series

    def residuals(self, base, candidate, extension, conditions):
        theta = float(extension[0]) if candidate else 0.0
        return {"c/s": theta * LINE_X - self.y}


def test_a_fit_held_on_its_bound_keeps_the_information_its_data_carry():
    """The optimum sits on theta = 0; its standard error is the data's, sigma / sqrt(sum x^2), not
    the zero of a vanishing Jacobian, and its interval reaches from the bound upwards."""
    problem = _Line()
    fitted = fit(problem, problem.candidate, problem.conditions)
    assert fitted.at_bounds == ("theta",) and fitted.values[0] < 1e-9
    np.testing.assert_allclose(
        fitted.information[0, 0], (LINE_X @ LINE_X) / LINE_NOISE**2, rtol=1e-6
    )
    (row,) = fitted.parameter_table()
    assert row["ci95"][0] == 0.0 < row["ci95"][1]


def test_a_one_sided_extension_at_its_zero_bound_is_at_the_baseline_not_held_on_a_bound():
    """A regurgitant conductance fitted to its lower bound 0 (within the fit's start margin) asks
    for none of itself: not 'on its bound'; at its upper bound it asks for more than its range
    allows."""
    import numpy as np

    from cardiocal.discrepancy.candidates import Candidate, Parameter
    from cardiocal.discrepancy.selection import Fit, extension_on_bound

    candidate = Candidate("leak", "a leak", (Parameter("g", "m3/(Pa s)", 0.0, 1e-8, 0.0, 1e-9),))

    def fitted(value):
        names = ("base", "g")
        return Fit(
            candidate,
            np.array([1.0, value]),
            np.eye(2),
            np.eye(2),
            1.0,
            10,
            {},
            names,
            ("1", "m3/(Pa s)"),
            at_bounds=("g",),
        )

    assert extension_on_bound(candidate, fitted(2.9e-17)) == []
    assert extension_on_bound(candidate, fitted(0.0)) == []
    assert extension_on_bound(candidate, fitted(1e-8)) == ["g"]


def test_a_parameter_the_residuals_do_not_depend_on_spans_its_bounds():
    """A candidate whose parameter has no effect at the optimum (a restraint the loop never reaches)
    is not determined: its interval is its whole range, not a point."""
    import numpy as np

    from cardiocal.discrepancy.candidates import Candidate, Parameter
    from cardiocal.discrepancy.selection import fit

    class Inert(ProblemDefaults):
        base_parameters = (Parameter("level", "1", -10.0, 10.0, 0.5, 1.0),)
        candidates = {
            "inert": Candidate(
                "inert", "acts on nothing", (Parameter("k", "Pa", 0.0, 5e4, 0.0, 1e3),)
            )
        }
        conditions = ("a", "b")
        folds = ((("a",), ("b",)), (("b",), ("a",)))
        noise_sd = {"a": 0.1, "b": 0.1}
        nuisance_parameters = 0

        def residuals(self, base, candidate, extension, conditions):
            rng = np.random.default_rng(1)
            return {c: base[0] - 1.0 + 0.1 * rng.normal(size=50) for c in conditions}

    problem = Inert()
    result = fit(problem, problem.candidates["inert"], problem.conditions)
    low, high = result.ci95()[1]
    assert (low, high) == (0.0, 5e4) and result.standard_errors[1] == 5e4
    assert abs(result.values[0] - 1.0) < 3 * result.standard_errors[0] < 0.1


def test_a_capped_fit_reports_the_evaluations_of_its_cap_not_one_more():
    """Rosenbrock's valley from (-1.2, 1) takes dozens of trust-region steps. Capped at n, the fit
    says it stopped at its cap of n, the optimiser's count: at caps 3, 6, 9 and 14 its last trial
    step is rejected and the engine evaluates the returned point again, which must not count.
    Uncapped it reaches the minimum (1, 1)."""
    from cardiocal.calibrate.lsq import fit as calibration_fit

    def rosenbrock(points):
        x, y = points[:, 0], points[:, 1]
        return np.stack([10.0 * (y - x**2), 1.0 - x], axis=1)

    for cap in (3, 5, 6, 9, 14):
        ending = calibration_fit(
            rosenbrock, ("x", "y"), [-1.2, 1.0], [-5, -5], [5, 5], max_iterations=cap
        ).ending()
        assert not ending["converged"] and ending["jacobians"] == cap, (cap, ending)
        assert ending["in_words"].startswith(f"stopped at its cap of {cap} jacobians")
    free = calibration_fit(
        rosenbrock, ("x", "y"), [-1.2, 1.0], [-5, -5], [5, 5], max_iterations=200
    )
    assert free.converged
    np.testing.assert_allclose(free.value, [1.0, 1.0], atol=1e-6)
