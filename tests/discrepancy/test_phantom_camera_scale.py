"""The camera-scale candidate follows the material points its scale error moves.

A marker camera whose scale is off by 1 + s about its optical axis c sees both the displacement
and the rest positions scaled, so the stage's marker references p' (under the seen rest positions)
are not the material points p = c + (p' - c) / (1 + s) it tracks. With an affine motion
u(X, t) = A(t) X the candidate's first-order correction, (1 + s) u(p') - s grad u (p' - c), is
exact: the fit recovers s to its statistical error. Without the gradient term (the candidate as a
factor on the displacement alone) the same data give an estimate off by many standard errors,
the bias the phantom's confusion table measured (13-28 % short on development seeds).
"""

from __future__ import annotations

import numpy as np

from cardiocal.discrepancy.phantom import CaseTrajectories, PhantomProblem, phantom_candidates
from cardiocal.discrepancy.selection import Settings, fit
from cardiocal.phantom.markers import MeasuredComponent

MARKERS = (1, 2, 3, 4)
#: true rest positions (mm); the camera looks along z and sees x (u) and y (v)
REST_MM = np.array([[8.0, 19.0, 30.0], [30.0, 24.0, 31.0], [26.0, 4.0, 29.0], [15.0, 7.0, 30.5]])
SCALE_ERROR = -0.05
NOISE_MM = 0.02
TIME_S = np.linspace(0.0, 1.0, 51)


def gradient(time_s: np.ndarray) -> np.ndarray:
    """A(t) (n_steps, 3, 3): a stretch-and-shear cycle of the gel, zero at rest."""
    shape = np.sin(np.pi * time_s) ** 2
    A = np.array([[0.08, 0.03, -0.02], [-0.04, 0.12, 0.01], [0.02, -0.05, -0.10]])
    return shape[:, None, None] * A


def problem(gradient_known: bool, seed: int = 0) -> PhantomProblem:
    centre = REST_MM.mean(axis=0) * np.array([1.0, 1.0, 0.0])
    seen_rest = REST_MM.copy()
    seen_rest[:, :2] = centre[:2] + (1.0 + SCALE_ERROR) * (REST_MM[:, :2] - centre[:2])
    A = gradient(TIME_S)
    model_displacement = np.einsum(
        "tij,mj->tmi", A, seen_rest
    )  # the FE run at the stage's references
    model_gradient = (
        np.repeat(A[:, None], len(MARKERS), axis=1)
        if gradient_known
        else np.zeros((TIME_S.size, len(MARKERS), 3, 3))
    )
    stack = model_displacement[None]
    trajectories = CaseTrajectories(
        TIME_S,
        MARKERS,
        {"base_compliance": np.array([0.0]), "material_stiffening": np.array([0.0])},
        {"base_compliance": stack, "material_stiffening": stack},
        seen_rest,
        model_gradient,
    )
    rng = np.random.default_rng(seed)
    frames = np.arange(0.0, 1.0 + 1e-9, 1.0 / 100.0)
    true_displacement = np.einsum("tij,mj->tmi", gradient(frames), REST_MM)
    measured = []
    for row, marker in enumerate(MARKERS):
        for index, component in ((0, "u"), (1, "v")):
            seen = seen_rest[row, index] + (1.0 + SCALE_ERROR) * true_displacement[:, row, index]
            measured.append(
                MeasuredComponent(
                    marker, component, frames, seen + rng.normal(0.0, NOISE_MM, frames.size)
                )
            )
    return PhantomProblem(
        {"A": trajectories}, {"A": measured}, phantom_candidates(["camera_scale"])
    )


SEEDS = range(6)


def scale_fits(gradient_known: bool) -> tuple[float, float]:
    """Mean estimate of s over :data:`SEEDS` of the noise and its standard error."""
    values, errors = [], []
    for seed in SEEDS:
        case = problem(gradient_known, seed)
        result = fit(
            case, case.candidates["camera_scale"], case.conditions, Settings(tolerance=1e-12)
        )
        values.append(result.values[-1])
        errors.append(result.standard_errors[-1])
    return float(np.mean(values)), float(np.sqrt(np.mean(np.square(errors)) / len(SEEDS)))


def test_the_scale_error_is_recovered_with_the_moved_material_points():
    value, se = scale_fits(True)
    assert abs(value - SCALE_ERROR) < 3 * se, (value, se)


def test_a_factor_on_the_displacement_alone_is_biased():
    value, se = scale_fits(False)
    assert abs(value - SCALE_ERROR) > 10 * se, (value, se)


def test_every_phantom_candidate_is_the_baseline_at_zero():
    """The candidates are nested: at value 0 an observation candidate records the model's track
    unchanged and an FE candidate gives the baseline's material and fixed base; the FE set is
    the candidates that change the model, by their class."""
    from cardiocal.discrepancy.phantom import (
        CANDIDATES,
        FE_CANDIDATES,
        FECandidate,
        ObservationCandidate,
        physics,
    )

    track, time_s, shift = np.sin(np.linspace(0, 3, 40)), np.linspace(0, 1, 40), np.ones(40)
    for candidate in CANDIDATES.values():
        if isinstance(candidate, ObservationCandidate):
            recorded, frames = candidate.observe(0.0, track, time_s, shift)
            np.testing.assert_array_equal(recorded, track)
            np.testing.assert_array_equal(frames, time_s)
            moved, moved_frames = candidate.observe(0.01, track, time_s, shift)
            assert not (np.array_equal(moved, track) and np.array_equal(moved_frames, time_s))
        else:
            assert isinstance(candidate, FECandidate)
            material, base = candidate.physics(0.0, 36.75)
            reference, fixed = physics(None, 0.0, 36.75)
            invariants = np.array([3.0, 3.2, 4.5])
            assert base == fixed
            np.testing.assert_allclose(
                material.energy(invariants, invariants), reference.energy(invariants, invariants)
            )
    assert set(FE_CANDIDATES) == {"base_compliance", "material_stiffening"}
