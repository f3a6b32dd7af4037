"""The registration's error estimated on the model's motion: measured on a series whose motion the
model has exactly, it is that series' own registration error.

A slab (x, z in +-33 mm, y in +-5 mm) seen in the slice y = 0 (c1 = x, c2 = z) stretches along z
as the incompressible 2D stretch of tests/imaging/test_registration.py; the "FE solution" holds
that linear field at its P2 nodes, which P2 represents exactly. The series is rendered from the
exact motion with the slab's exact section, the estimate from the FE nodes and the mesh's section
of the slice, with the series' measured intensities and noise. With the same noise draw (the
estimate's first) the two series differ only by that sampling, so the estimate must equal the
series' own registration error (BSDIR minus the exact strain), frame by frame. The tags fade to a
third of their depth by 0.9 s and the noise is twice the shipped series', so that error is not
negligible.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from cardiocal.imaging.bsdir import COMPONENTS, bsdir_strain
from cardiocal.imaging.registration import BsdirSettings
from cardiocal.imaging.registration_error import (
    RegistrationErrorSettings,
    covariance_roots,
    measured_intensities,
    model_slice_motion,
    registration_error,
)
from cardiocal.imaging.strain import polygon_mask
from cardiocal.imaging.tagged import SliceGrid, TagSettings, render_tagged_frame
from cardiocal.imaging.tagged_io import TaggedSeries

GRID = SliceGrid((80, 80), (1.0, 1.0), (-39.5, -39.5))
HALF_MM = 33.0
TIMES_S = np.linspace(0.0, 0.9, 7)
FINAL_STRETCH = 0.15
TAGS = TagSettings(noise_sd=0.06)
#: the series' noise draw: the estimate's first, (seed 0, draw 0)
SEED = [0, 0]


def stretch_2d(amount: float):
    s = 1.0 + amount
    return lambda X: np.stack([X[:, 0] * (1 / np.sqrt(s) - 1), X[:, 1] * (s - 1)], axis=1)


def square(X):
    return (np.abs(X[:, 0]) < HALF_MM) & (np.abs(X[:, 1]) < HALF_MM)


@pytest.fixture(scope="module")
def slab_solution():
    """A Solution on the slab holding the exact stretch at its nodes at :data:`TIMES_S`."""
    from cardiocal.fe import Fixed, NeoHookean, solve_quasistatic
    from cardiocal.mesh import primitives

    mesh = primitives.beam(2 * HALF_MM, 10.0, 2 * HALF_MM, 8.0).translated(
        (-HALF_MM, -5.0, -HALF_MM)
    )
    solution = solve_quasistatic(mesh, NeoHookean(10.0), [Fixed("zmin")], [1.0])
    x, _, z = solution.space.nodes_mm
    amounts = FINAL_STRETCH * TIMES_S / TIMES_S[-1]
    u = np.zeros((TIMES_S.size, x.size, 3))
    for k, a in enumerate(amounts):
        u[k, :, 0] = x * (1 / np.sqrt(1 + a) - 1)
        u[k, :, 2] = z * a
    return dataclasses.replace(solution, times=TIMES_S.copy(), displacement_mm=u)


@pytest.fixture(scope="module")
def series():
    rng = np.random.default_rng(SEED)
    frames = np.stack(
        [
            render_tagged_frame(
                GRID, t, stretch_2d(FINAL_STRETCH * t / TIMES_S[-1]), square, TAGS, rng
            )
            for t in TIMES_S
        ]
    ).astype(np.float32)
    axes = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    return TaggedSeries(frames, TIMES_S.copy(), GRID, np.zeros(3), axes, Path("slab.h5"))


def test_the_series_intensities_and_noise_are_measured(series):
    pixels = square(GRID.pixel_centres_mm().reshape(-1, 2)).reshape(GRID.shape)
    tissue, background, noise = measured_intensities(series, pixels, TAGS.t1_s)
    assert tissue == pytest.approx(TAGS.tissue_intensity, rel=0.05)
    # the magnitude of background b plus noise: E|b + n| ~ sqrt(b^2 + sigma^2) at b / sigma = 4
    assert background == pytest.approx(np.hypot(TAGS.background_intensity, TAGS.noise_sd), rel=0.05)
    assert noise == pytest.approx(TAGS.noise_sd, rel=0.1)


def test_the_model_motion_is_the_fe_displacement_at_the_pixels(slab_solution, series):
    field_at, inside = model_slice_motion(slab_solution, series)
    centres = GRID.pixel_centres_mm()[inside]
    assert inside.sum() == square(GRID.pixel_centres_mm().reshape(-1, 2)).sum()
    exact = stretch_2d(FINAL_STRETCH * 0.3 / TIMES_S[-1])(centres)
    np.testing.assert_allclose(field_at(0.3)(centres), exact, atol=1e-9)


def test_on_the_series_own_motion_the_estimate_is_its_registration_error(slab_solution, series):
    sector = {"S": polygon_mask(GRID, [[-22, -22], [22, -22], [22, 22], [-22, 22]])}
    settings = BsdirSettings(grid_shifts=(0.0,))
    measured = bsdir_strain(series, sector, settings).sector_strain["S"]
    s = 1.0 + FINAL_STRETCH * TIMES_S / TIMES_S[-1]
    exact = {"Err": 0.5 * (1 / s - 1), "Ezz": 0.5 * (s**2 - 1), "Erz": 0.0 * s}
    actual = {c: measured[c] - exact[c] for c in COMPONENTS}
    estimate = registration_error(
        slab_solution,
        series,
        sector,
        settings,
        RegistrationErrorSettings(tag_spacing_mm=TAGS.tag_spacing_mm, t1_s=TAGS.t1_s, draws=1),
    )[0]["S"]
    both = np.concatenate([[actual[c], estimate[c]] for c in COMPONENTS], axis=1)
    rms_actual = np.sqrt(np.mean(both[0] ** 2))
    assert rms_actual > 1e-3  # the tags fade and the noise is high: an error worth estimating
    # frame by frame, to the sampling of the motion between the pixels and of the mesh's section
    assert np.sqrt(np.mean((both[1] - both[0]) ** 2)) < 0.3 * rms_actual


def test_the_covariance_of_draws_of_a_growing_correlated_error_is_recovered():
    """Draws of e_i = a_i z_i, z an AR(1) process of lag-one correlation 0.7 and a growing as the
    tags fade (a_0 = 0 at the reference): the covariance's SD and correlation come back from 400
    draws (to 10 % and 0.05), and its root R gives R R^T = C."""
    rng = np.random.default_rng(11)
    n, rho = 19, 0.7
    size = np.linspace(0.0, 0.02, n)
    z = np.zeros((400, n))
    z[:, 0] = rng.normal(size=400)
    for i in range(1, n):
        z[:, i] = rho * z[:, i - 1] + np.sqrt(1 - rho**2) * rng.normal(size=400)
    root = covariance_roots(size * z)
    covariance = root @ root.T
    np.testing.assert_allclose(np.sqrt(np.diag(covariance))[2:-1], size[2:-1], rtol=0.1)
    assert covariance[0, 0] == 0.0
    sd = np.sqrt(np.diag(covariance))
    correlation = covariance[5:-1, 6:].diagonal() / (sd[5:-1] * sd[6:])
    np.testing.assert_allclose(correlation, rho, atol=0.05)
