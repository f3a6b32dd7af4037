"""The FE candidates' model between runs (cardiocal.discrepancy.phantom.CaseTrajectories).

With slopes, the runs are interpolated by cubic Hermite polynomials: exact for a response that is
a cubic in the parameter, with the runs' values and slopes at the runs, and continued by the end
run's tangent beyond them. Without slopes (a sweep), PCHIP clipped to the swept range.
"""

from __future__ import annotations

import numpy as np

from cardiocal.discrepancy.phantom import CaseTrajectories

TIME_S = np.linspace(0.0, 1.0, 5)
SHAPE = np.sin(np.pi * TIME_S)[:, None, None] * np.array(
    [[[0.0, 1.0, -2.0]], [[0.0, 0.5, -3.0]]]
).reshape(1, 2, 3)


def cubic(theta: float) -> np.ndarray:
    """A response cubic in the parameter: U = S (theta - 0.3 theta^2 + 0.02 theta^3)."""
    return SHAPE * (theta - 0.3 * theta**2 + 0.02 * theta**3)


def cubic_slope(theta: float) -> np.ndarray:
    return SHAPE * (1.0 - 0.6 * theta + 0.06 * theta**2)


def trajectories(values, slopes: bool = True) -> CaseTrajectories:
    values = np.asarray(values, dtype=float)
    stack = np.stack([cubic(v) for v in values])
    slope = {"base_compliance": np.stack([cubic_slope(v) for v in values])} if slopes else None
    return CaseTrajectories(
        TIME_S,
        (1, 2),
        {"base_compliance": values},
        {"base_compliance": stack},
        np.zeros((2, 3)),
        np.zeros((TIME_S.size, 2, 3, 3)),
        slope,
        cubic(0.0),
    )


def test_hermite_runs_reproduce_a_cubic_response_between_runs_and_its_tangent_beyond():
    model = trajectories([0.0]).with_run("base_compliance", 4.0, cubic(4.0), cubic_slope(4.0))
    assert model.values["base_compliance"].tolist() == [0.0, 4.0]
    for theta in (0.0, 1.3, 2.5, 4.0):
        np.testing.assert_allclose(model.at("base_compliance", theta), cubic(theta), atol=1e-12)
    np.testing.assert_allclose(
        model.at("base_compliance", 6.0), cubic(4.0) + 2.0 * cubic_slope(4.0), atol=1e-12
    )
    # one run: the first-order model, a Gauss-Newton step's
    np.testing.assert_allclose(
        trajectories([0.0]).at("base_compliance", 0.5), 0.5 * cubic_slope(0.0), atol=1e-12
    )
    np.testing.assert_allclose(model.at(None, 3.0), cubic(0.0))  # the baseline


def test_a_run_added_out_of_order_is_sorted_in():
    model = trajectories([0.0, 5.0]).with_run("base_compliance", 2.0, cubic(2.0), cubic_slope(2.0))
    assert model.values["base_compliance"].tolist() == [0.0, 2.0, 5.0]
    np.testing.assert_allclose(model.displacement_mm["base_compliance"][1], cubic(2.0))
    np.testing.assert_allclose(model.slope_mm["base_compliance"][1], cubic_slope(2.0))


def test_a_sweep_without_slopes_is_pchip_clipped_to_its_range():
    sweep = trajectories([0.0, 2.0, 5.0], slopes=False)
    np.testing.assert_allclose(sweep.at("base_compliance", 2.0), cubic(2.0), atol=1e-12)
    np.testing.assert_allclose(sweep.at("base_compliance", 9.0), cubic(5.0), atol=1e-12)
    assert (
        np.abs(sweep.at("base_compliance", 1.0) - cubic(1.0)).max() > 1e-4
    )  # an interpolant, not the response
