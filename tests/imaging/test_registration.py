"""BSDIR on analytic deformations rendered as tagged images: displacement and strain recovered."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from cardiocal.errors import InputError
from cardiocal.imaging.registration import (
    BsdirSettings,
    displacement_on_grid,
    faded_references,
    initial_transform,
    register_series,
    to_sitk,
)
from cardiocal.imaging.strain import (
    green_strain_2d,
    long_axis_cylindrical,
    polygon_mask,
    sector_mean,
)
from cardiocal.imaging.tagged import SliceGrid, TagSettings, render_tagged_frame
from cardiocal.imaging.tagged_io import read_sectors, read_tagged_series

GRID = SliceGrid((80, 80), (1.0, 1.0), (-39.5, -39.5))
TISSUE_HALF_WIDTH_MM = 33.0


def stretch(amount):
    """Homogeneous incompressible (2D) stretch along c2: F = diag(1/sqrt(s), s), s = 1 + amount."""
    s = 1.0 + amount
    return lambda X: np.stack([X[:, 0] * (1 / np.sqrt(s) - 1), X[:, 1] * (s - 1)], axis=1)


def shear(amount):
    """Simple shear u_1 = gamma * X_2."""
    return lambda X: np.stack([amount * X[:, 1], np.zeros(len(X))], axis=1)


def rotation(amount):
    """Torsion about the long axis seen in a short-axis slice: a rigid rotation (zero strain)."""
    c, s = np.cos(amount), np.sin(amount)
    return lambda X: np.stack(
        [(c - 1) * X[:, 0] - s * X[:, 1], s * X[:, 0] + (c - 1) * X[:, 1]], axis=1
    )


def square(X):
    return (np.abs(X[:, 0]) < TISSUE_HALF_WIDTH_MM) & (np.abs(X[:, 1]) < TISSUE_HALF_WIDTH_MM)


@pytest.mark.parametrize(
    "family, final", [(stretch, 0.10), (shear, 0.15), (rotation, np.deg2rad(20.0))]
)
def test_bsdir_recovers_analytic_deformation(family, final):
    rng = np.random.default_rng(0)
    times = np.linspace(0.0, 0.4, 5)
    frames = np.stack(
        [
            render_tagged_frame(GRID, t, family(final * t / times[-1]), square, TagSettings(), rng)
            for t in times
        ]
    )
    displacement = register_series(frames, GRID, BsdirSettings())
    centres = GRID.pixel_centres_mm().reshape(-1, 2)
    truth = family(final)(centres).reshape(GRID.shape + (2,))
    inner = polygon_mask(GRID, [[-22, -22], [22, -22], [22, 22], [-22, 22]])
    rmse_px = (
        np.sqrt(np.mean(np.sum((displacement[-1] - truth) ** 2, axis=-1)[inner]))
        / GRID.spacing_mm[0]
    )
    assert rmse_px < 1 / 3
    measured = long_axis_cylindrical(green_strain_2d(displacement[-1], GRID), GRID)
    exact = long_axis_cylindrical(green_strain_2d(truth, GRID), GRID)
    for component in ("Err", "Ezz"):
        assert (
            abs(sector_mean(measured[component], inner) - sector_mean(exact[component], inner))
            < 0.01
        ), component
    # a rigid rotation has no strain; a strain that is there must be seen (the test can fail)
    if family is stretch:
        assert sector_mean(measured["Ezz"], inner) == pytest.approx(0.5 * (1.1**2 - 1), abs=0.01)


def long_axis_torsion(twist_rad_per_mm):
    """Torsion about the long axis (c1 = 0 line), theta = tau z, seen in the long-axis slice y = 0
    (c1 = x, c2 = z): the in-plane part of u = (x (cos theta - 1), 0, x sin theta)."""
    return lambda X: np.stack(
        [X[:, 0] * (np.cos(twist_rad_per_mm * X[:, 1]) - 1), np.zeros(len(X))], axis=1
    )


def test_bsdir_recovers_torsion_in_the_long_axis_slice():
    """Registered torsion: a strain field that varies along z (E_rr = (cos^2 theta - 1) / 2,
    E_rz = -|x| tau sin theta cos theta / 2), recovered per sector to 0.01 and a third of a
    pixel."""
    twist = 0.015  # rad/mm: 0.33 rad at z = 22 mm, |E_rr| up to 0.05
    rng = np.random.default_rng(1)
    times = np.linspace(0.0, 0.4, 5)
    frames = np.stack(
        [
            render_tagged_frame(
                GRID, t, long_axis_torsion(twist * t / times[-1]), square, TagSettings(), rng
            )
            for t in times
        ]
    )
    displacement = register_series(frames, GRID, BsdirSettings())
    truth = long_axis_torsion(twist)(GRID.pixel_centres_mm().reshape(-1, 2)).reshape(
        GRID.shape + (2,)
    )
    inner = polygon_mask(GRID, [[-22, -22], [22, -22], [22, 22], [-22, 22]])
    rmse_px = (
        np.sqrt(np.mean(np.sum((displacement[-1] - truth) ** 2, axis=-1)[inner]))
        / GRID.spacing_mm[0]
    )
    assert rmse_px < 1 / 3
    measured = long_axis_cylindrical(green_strain_2d(displacement[-1], GRID), GRID)
    exact = long_axis_cylindrical(green_strain_2d(truth, GRID), GRID)
    sectors = {
        "apical": polygon_mask(GRID, [[-22, -22], [22, -22], [22, -8], [-22, -8]]),
        "basal": polygon_mask(GRID, [[-22, 8], [22, 8], [22, 22], [-22, 22]]),
    }
    for name, sector in sectors.items():
        for component in ("Err", "Ezz", "Erz"):
            assert (
                abs(
                    sector_mean(measured[component], sector) - sector_mean(exact[component], sector)
                )
                < 0.01
            ), (name, component)
        # the strain is there and is seen: E_rr and E_rz both clearly negative away from z = 0
        assert (
            sector_mean(measured["Err"], sector) < -0.01
            and sector_mean(measured["Erz"], sector) * np.sign(sector_mean(exact["Erz"], sector))
            > 0.01
        ), name


@pytest.mark.parametrize("shift", [0.0, 0.25, 0.5, 0.9])
def test_a_shifted_control_grid_still_covers_the_image(shift):
    """Every coefficient set to 1 mm along c1 is a uniform 1 mm translation wherever the cubic
    B-splines sum to one: over the whole image only if the grown domain still covers it (outside
    its support a B-spline transform does not move a point)."""
    fixed = to_sitk(np.zeros(GRID.shape), GRID)
    unshifted = initial_transform(fixed, BsdirSettings())
    transform = initial_transform(fixed, BsdirSettings(), shift)
    cell = np.asarray(unshifted.GetTransformDomainPhysicalDimensions()) / np.asarray(
        unshifted.GetTransformDomainMeshSize()
    )
    np.testing.assert_allclose(
        np.asarray(transform.GetTransformDomainOrigin()),
        np.asarray(unshifted.GetTransformDomainOrigin()) - shift * cell,
    )
    coefficients = np.zeros(transform.GetNumberOfParameters())
    coefficients[: coefficients.size // 2] = 1.0  # the c1 coefficients come first
    transform.SetParameters(coefficients.tolist())
    displacement = displacement_on_grid(transform, GRID)
    np.testing.assert_allclose(displacement[..., 0], 1.0, atol=1e-9)
    np.testing.assert_allclose(displacement[..., 1], 0.0, atol=1e-9)


def test_the_control_grid_spacing_may_differ_between_the_slice_axes():
    """``grid_spacing_mm`` = [along c1, along c2]: the cells are about that size on each axis, and
    one number is the same spacing on both."""
    fixed = to_sitk(np.zeros(GRID.shape), GRID)
    extent_mm = np.asarray(fixed.GetSize()) * np.asarray(fixed.GetSpacing())
    for spacing in ((16.0, 8.0), (8.0, 16.0)):
        transform = initial_transform(fixed, BsdirSettings(grid_spacing_mm=spacing))
        cell_mm = extent_mm / np.asarray(transform.GetTransformDomainMeshSize())
        np.testing.assert_allclose(cell_mm, spacing, rtol=0.25)
    same = initial_transform(fixed, BsdirSettings(grid_spacing_mm=12.0))
    pair = initial_transform(fixed, BsdirSettings(grid_spacing_mm=(12.0, 12.0)))
    assert same.GetTransformDomainMeshSize() == pair.GetTransformDomainMeshSize()


def test_bsdir_averaged_over_grid_placements_recovers_a_stretch():
    """The mean over two control-grid placements recovers a 10 % stretch as one placement does,
    and each placement alone is a registration that differs from the other (so the mean is not
    one of them repeated)."""
    rng = np.random.default_rng(0)
    times = np.linspace(0.0, 0.4, 5)
    frames = np.stack(
        [
            render_tagged_frame(GRID, t, stretch(0.10 * t / times[-1]), square, TagSettings(), rng)
            for t in times
        ]
    )
    placements = [
        register_series(frames, GRID, BsdirSettings(grid_shifts=(shift,)))[-1]
        for shift in (0.0, 0.5)
    ]
    mean = register_series(frames, GRID, BsdirSettings(grid_shifts=(0.0, 0.5)))[-1]
    np.testing.assert_allclose(mean, 0.5 * (placements[0] + placements[1]), atol=1e-12)
    assert np.max(np.abs(placements[0] - placements[1])) > 1e-3
    inner = polygon_mask(GRID, [[-22, -22], [22, -22], [22, 22], [-22, 22]])
    measured = long_axis_cylindrical(green_strain_2d(mean, GRID), GRID)
    assert sector_mean(measured["Ezz"], inner) == pytest.approx(0.5 * (1.1**2 - 1), abs=0.01)
    assert abs(sector_mean(measured["Err"], inner) - 0.5 * (1 / 1.1 - 1)) < 0.01


def test_green_strain_of_exact_fields():
    centres = GRID.pixel_centres_mm().reshape(-1, 2)
    for family, amount, expected in [
        (stretch, 0.2, [[0.5 * (1 / 1.2 - 1), 0], [0, 0.5 * (1.44 - 1)]]),
        (shear, 0.3, [[0, 0.15], [0.15, 0.045]]),
        (rotation, 0.9, [[0, 0], [0, 0]]),
    ]:
        field = family(amount)(centres).reshape(GRID.shape + (2,))
        np.testing.assert_allclose(
            green_strain_2d(field, GRID)[10:-10, 10:-10].mean(axis=(0, 1)), expected, atol=1e-10
        )


def _write_series(path, frames, times, spacing=(1.0, 1.0), axes=((1.0, 0.0, 0.0), (0.0, 0.0, 1.0))):
    with h5py.File(path, "w") as handle:
        handle["frames"] = frames
        handle["frame_time_s"] = times
        if spacing is not None:
            handle.attrs["pixel_spacing_mm"] = spacing
        handle.attrs["origin_mm"] = GRID.origin_mm
        handle.attrs["slice_origin_mm"] = [0.0, 0.0, 0.0]
        handle.attrs["slice_axes"] = axes


def test_tagged_reader_bad_input(tmp_path):
    frames = np.ones((3,) + GRID.shape)
    good = tmp_path / "good.h5"
    _write_series(good, frames, [0.0, 0.1, 0.2])
    assert read_tagged_series(good).grid.shape == GRID.shape
    cases = {
        "frame_time_s": (lambda p: _write_series(p, frames, [0.0, 0.2, 0.1]), "do not increase"),
        "pixel_spacing_mm": (
            lambda p: _write_series(p, frames, [0.0, 0.1, 0.2], spacing=None),
            "missing attribute",
        ),
        "frames": (
            lambda p: _write_series(p, np.ones(GRID.shape), [0.0]),
            "frames of different shapes",
        ),
        "slice_axes": (
            lambda p: _write_series(
                p, frames, [0.0, 0.1, 0.2], axes=((1.0, 0.0, 0.0), (0.0, 0.0, 10.0))
            ),
            "must be orthonormal, got lengths \\[1.0, 10.0\\]",
        ),
    }
    for field, (write, message) in cases.items():
        path = tmp_path / f"bad_{field}.h5"
        write(path)
        with pytest.raises(InputError, match=message) as error:
            read_tagged_series(path)
        assert str(error.value).startswith(f"{path}: {field}: ")


def test_frame_times_in_ms_are_refused_before_the_fe_strains(tmp_path):
    """Frame times written in ms lie beyond the simulated 1 s cycle: refused, not clipped to its
    end."""
    from types import SimpleNamespace

    from cardiocal.imaging.bsdir import fe_sector_strain

    path = tmp_path / "ms.h5"
    _write_series(path, np.ones((3,) + GRID.shape), [0.0, 100.0, 200.0])
    solution = SimpleNamespace(times=np.linspace(0.0, 1.0, 21))
    with pytest.raises(
        InputError,
        match=(
            r"ms.h5: frame_time_s: frame time 100 s outside the simulated cycle 0-1 s \(times in "
            r"ms\?\)"
        ),
    ):
        fe_sector_strain(solution, read_tagged_series(path), {})


def test_sector_outside_image(tmp_path):
    sectors = tmp_path / "sectors.yaml"
    sectors.write_text("sectors:\n  A: {polygon_mm: [[0, 0], [10, 0], [10, 90]]}\n")
    with pytest.raises(InputError, match="sectors.A.polygon_mm: sector outside the image"):
        read_sectors(sectors, GRID)
    sectors.write_text("sectors:\n  A: {polygon_mm: [[0, 0], [10, 0], [10, 10]]}\n")
    assert read_sectors(sectors, GRID)["A"].sum() > 30


def test_green_strain_of_torsion_seen_in_the_long_axis_slice():
    """Exact torsion about the long axis, theta = tau z, on the slice y = 0 (c1 = x, c2 = z):
    u = (x (cos theta - 1), 0, x sin theta) in (c1, c2, normal). The 3D Green strain has
    E_zz = (tau r)^2 / 2, E_rr = E_rz = 0; the in-plane motion alone gives (tau r sin theta)^2 / 2:
    the slice misses the through-plane part (tau r cos theta)^2 / 2."""
    tau = 0.004  # rad/mm: 0.28 rad of twist over 70 mm
    X = GRID.pixel_centres_mm()
    x, z = X[..., 0], X[..., 1]
    theta = tau * z
    u = np.stack([x * (np.cos(theta) - 1), np.zeros_like(x), x * np.sin(theta)], axis=-1)
    inner = (slice(5, -5), slice(5, -5))
    full = long_axis_cylindrical(green_strain_2d(u, GRID), GRID)
    np.testing.assert_allclose(full["Ezz"][inner], 0.5 * (tau * x[inner]) ** 2, atol=1e-5)
    np.testing.assert_allclose(full["Err"][inner], 0.0, atol=1e-5)
    np.testing.assert_allclose(full["Erz"][inner], 0.0, atol=1e-5)
    seen = long_axis_cylindrical(green_strain_2d(u[..., :2], GRID), GRID)
    np.testing.assert_allclose(
        seen["Ezz"][inner], 0.5 * (tau * x[inner] * np.sin(theta[inner])) ** 2, atol=1e-5
    )


def test_a_sector_mostly_outside_the_mesh_is_refused_naming_it(tmp_path):
    """The slice y = 0 through a thick tube (radii 10-20 mm, height 30 mm): a sector in the wall is
    sampled, one in the lumen (no pixel in the mesh) or half of whose pixels lie in the lumen is
    refused with the sectors file and the sector's field, not averaged over what is left."""
    from cardiocal.fe import Fixed, NeoHookean, solve_quasistatic
    from cardiocal.imaging.bsdir import fe_sector_strain
    from cardiocal.mesh import primitives

    solution = solve_quasistatic(
        primitives.thick_tube(10.0, 20.0, 30.0, 6.0),
        NeoHookean(10.0),
        [Fixed("bottom")],
        [0.5, 1.0],
    )
    path = tmp_path / "series.h5"
    _write_series(path, np.ones((3,) + GRID.shape), [0.5, 0.75, 1.0])
    series = read_tagged_series(path)
    polygons = {
        "wall": [[12.0, 5.0], [18.0, 5.0], [18.0, 25.0], [12.0, 25.0]],
        "lumen": [[-5.0, 5.0], [5.0, 5.0], [5.0, 25.0], [-5.0, 25.0]],
        "straddling": [[2.0, 5.0], [16.0, 5.0], [16.0, 25.0], [2.0, 25.0]],
    }
    masks = {name: polygon_mask(GRID, np.array(polygon)) for name, polygon in polygons.items()}
    strain = fe_sector_strain(solution, series, {"wall": masks["wall"]}, "sectors.yaml")
    assert np.all(np.abs(strain["wall"]["Ezz"]) < 1e-9)  # the tube is not loaded
    for name, share in (("lumen", r"only 0 of its \d+"), ("straddling", r"only \d+ of its \d+")):
        with pytest.raises(
            InputError,
            match=(
                rf"^sectors.yaml: sectors\.{name}\.polygon_mm: {share} pixel centres lie in the FE "
                r"mesh"
            ),
        ):
            fe_sector_strain(solution, series, {name: masks[name]}, "sectors.yaml")


def test_faded_references_are_the_frames_of_a_wall_at_rest():
    """A wall at rest whose SPAMM tags fade with T1 (module docstring of
    cardiocal.imaging.registration): every frame is exactly its faded reference
    F + a_k (L - F), a_k from the image means, whatever the tissue map, tag pattern and T1;
    a series whose mean does not change has frame 0 as every reference."""
    rng = np.random.default_rng(3)
    rho = np.clip(rng.uniform(-0.5, 1.5, (30, 40)), 0.0, 1.0)  # tissue fraction, partial volume
    tags = rng.uniform(0.0, 1.0, rho.shape)
    background = 0.12
    depth = np.exp(-np.array([0.0, 0.1, 0.35, 0.6, 0.9]) / 0.7)
    frames = np.stack([rho * (1 - d * (1 - tags)) + (1 - rho) * background for d in depth])
    references = faded_references(frames)
    np.testing.assert_allclose(references, frames, rtol=0, atol=1e-12)
    assert np.abs(frames[2] - frames[0]).max() > 0.3  # the fading is there to be modelled
    steady = np.stack([frames[0]] * 3)
    np.testing.assert_array_equal(faded_references(steady), steady)
