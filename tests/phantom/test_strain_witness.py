"""The tagged-MRI sector strains as a second witness of the phantom family.

On the 8 mm tube (conftest.py) two sectors of the plane y = 0 stand for the tagged slice's sectors.
The runs carry the sectors' mean Err, Ezz, Erz and their exact slopes (dE = sym(F^T grad du), exact
because E is quadratic in u): a run's slope must be the central difference of the strains of runs
at c +- h. Then the markers and the strains of an elastic base of compliance 4 mm are "measured"
(two noise draws) and fitted together on the FE model: the estimate must be right to its standard
error, and the strains, which respond to the base's support, must narrow its interval against the
markers alone (mostly through Student's t of more witnesses), and the strains alone must recover
the compliance.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import yaml

from cardiocal.discrepancy import Settings
from cardiocal.discrepancy.fe_runs_store import read_fe_runs, write_fe_runs
from cardiocal.discrepancy.phantom import (
    CANDIDATES,
    MeasuredStrain,
    PhantomProblem,
    StrainWitness,
    discovery_library,
    physics,
    strain_contribution,
    strain_sentence,
)
from cardiocal.discrepancy.phantom_fe import (
    CaseModel,
    GeometryError,
    MeshError,
    RefineSettings,
    analyse_on_fe,
    locate_sectors,
    run_sector_strains,
)
from cardiocal.discrepancy.selection import analyse, fit
from cardiocal.errors import InputError
from cardiocal.fe import NeoHookean
from cardiocal.imaging.bsdir import COMPONENTS
from cardiocal.imaging.strain_store import SectorStrains
from cardiocal.imaging.tagged import SliceGrid, TagSettings, render_tagged_frame
from cardiocal.io import Meta
from cardiocal.phantom.drive import BaseSupport
from cardiocal.phantom.markers import MeasuredComponent, model_at_frames
from cardiocal.phantom.simulate import simulate_cycle
from cardiocal.synth.truth_run import truth_motion_table

from .conftest import STUDY_GEOMETRY_RADIAL_SCALE, STUDY_MESH_ERROR
from .hidden_phantom import coverage_row
from .segmented_tube import segmented_walls, walls_error
from .test_discrepancy_fe import MU_KPA, OPTIONS, STEP_S, TRUE_COMPLIANCE_MM, references

MARKER_NOISE_MM = 0.05
STRAIN_NOISE = 0.003


def sector_points() -> dict[str, np.ndarray]:
    """Two sectors of the plane y = 0 in the tube's wall (10 < r < 20 mm): near the base and
    mid-way."""
    x, z = np.meshgrid(np.arange(12.0, 18.1, 1.5), np.arange(-14.0, -6.9, 1.5))
    near_base = np.stack([x.ravel(), np.zeros(x.size), z.ravel()])
    return {
        "A": near_base,
        "B": near_base * np.array([[-1.0], [1.0], [1.0]]) + np.array([[0.0], [0.0], [-14.0]]),
    }


def strains_of(run, located) -> np.ndarray:
    """(n_steps + 1, n_sectors, 3) the sector strains of a run, zero at rest."""
    return run_sector_strains(run.solution, located)[0]


def measured_of(
    run, rng: np.random.Generator, strain_noise: float
) -> tuple[list[MeasuredComponent], list[MeasuredStrain]]:
    """A case's measured markers (v and w at 200 frames/s, an unknown rest position, 0.05 mm of
    noise) and sector strains (Ezz and Erz at 19 tagged frames, ``strain_noise``) of a truth run."""
    frames = np.arange(0.0, 1.0 + 1e-9, 1.0 / 200.0)
    tagged_frames = np.arange(1, 20) * 0.05
    strain = strains_of(run, locate_sectors(run.solution, sector_points()))
    markers = [
        MeasuredComponent(
            m,
            component,
            frames,
            rng.normal(0.0, 20.0)
            + model_at_frames(run.time_s, run.marker_displacement_mm[:, row, axis], frames)
            + rng.normal(0.0, MARKER_NOISE_MM, frames.size),
        )
        for row, m in enumerate(run.marker_ids)
        for component, axis in (("v", 1), ("w", 2))
    ]
    strains = [
        MeasuredStrain(
            sector,
            component,
            tagged_frames,
            model_at_frames(run.time_s, strain[:, k, COMPONENTS.index(component)], tagged_frames)
            + rng.normal(0.0, strain_noise, tagged_frames.size),
        )
        for k, sector in enumerate(sector_points())
        for component in ("Ezz", "Erz")
    ]
    return markers, strains


def test_a_runs_strain_slope_is_the_derivative_of_its_strains(tube_phantom, tube_truth):
    from cardiocal.discrepancy.phantom import simulate_variant

    motion = truth_motion_table(tube_truth, "A")
    model = CaseModel(
        tube_phantom,
        motion,
        references(),
        MU_KPA,
        STEP_S,
        OPTIONS,
        candidates=("base_compliance",),
        strain_points=sector_points(),
    )
    model.solve_baseline()
    value, h = 2.0, 0.05
    trajectories = model.add_run("base_compliance", value)
    slope = trajectories.strain_slope["base_compliance"][1]
    plus, minus = (
        strains_of(
            simulate_variant(
                tube_phantom, motion, references(), "base_compliance", c, MU_KPA, STEP_S, OPTIONS
            ),
            model.strain_locations,
        )
        for c in (value + h, value - h)
    )
    difference = (plus - minus) / (2 * h)
    assert np.abs(difference).max() > 1e-3  # the sectors' strains respond to the base's support
    assert np.abs(slope - difference).max() < 1e-3 * np.abs(difference).max(), np.abs(
        slope - difference
    ).max()
    # the run's strains are those of its own solution, and the interpolant passes through them
    np.testing.assert_allclose(
        trajectories.strain_at("base_compliance", value),
        trajectories.strain["base_compliance"][1],
        rtol=0,
        atol=1e-12,
    )


@pytest.fixture(scope="module")
def measured_tube(tube_phantom, tube_truth):
    """(motion, markers, strains) of two noise draws of the FE at the true compliance."""
    motion = truth_motion_table(tube_truth, "A")
    material, base = physics("base_compliance", TRUE_COMPLIANCE_MM, MU_KPA)
    truth = simulate_cycle(tube_phantom, material, motion, base, references(), STEP_S, OPTIONS)
    markers, strains = {}, {}
    for case, seed in (("A", 1), ("B", 2)):
        markers[case], strains[case] = measured_of(truth, np.random.default_rng(seed), STRAIN_NOISE)
    return motion, markers, strains


def test_the_strains_narrow_the_compliance_interval(tube_phantom, measured_tube, tmp_path):
    motion, markers, strains = measured_tube
    candidates = {name: CANDIDATES[name] for name in ("base_compliance", "camera_scale")}
    settings = Settings(bootstrap_samples=200, seed=1, min_gain_percent=2.0)
    models = {
        case: CaseModel(
            tube_phantom,
            motion,
            references(),
            MU_KPA,
            STEP_S,
            OPTIONS,
            strain_points=sector_points(),
        )
        for case in markers
    }
    analysis, problem = analyse_on_fe(
        models,
        markers,
        candidates,
        settings,
        RefineSettings(tolerance_se=1.0, max_runs=6),
        workers=2,
        measured_strain=strains,
    )
    assert analysis.cause == "base_compliance", analysis.ranking
    (parameter,) = analysis.extension_parameters()
    assert abs(parameter["value"] - TRUE_COMPLIANCE_MM) < 3 * parameter["standard_error"], parameter
    assert parameter["ci95"][0] < TRUE_COMPLIANCE_MM < parameter["ci95"][1], parameter
    assert "strain sectors" in analysis.extended.uncertainty_method

    markers_only = problem.without_strains()
    contribution = strain_contribution(
        analysis,
        analyse(
            markers_only, settings, library=lambda series: discovery_library(markers_only, series)
        ),
        problem,
    )
    row = contribution["candidates"]["base_compliance"]
    # the interval narrows (0.61 of its width here), but mostly because 5 witnesses instead of 3
    # give Student's t more degrees of freedom (0.65 alone): the noise-only SE falls only to 0.97
    # of the markers' at this strain noise (the markers' 400 frames a series dominate)
    assert row["width_ratio"] < 1.0 and row["standard_error_ratio"] < 1.0, row
    # the strains alone pin the compliance: the whole chain (FE sector strains, their slopes, the
    # residuals) carries the base's support
    strains_only = PhantomProblem(
        problem.trajectories, {case: [] for case in markers}, candidates, strains
    )
    alone = fit(
        strains_only,
        candidates["base_compliance"],
        strains_only.conditions,
        settings,
        np.array([1.0]),
    )
    alone_se = float(np.sqrt(alone.covariance[-1, -1]))
    assert abs(alone.values[-1] - TRUE_COMPLIANCE_MM) < 3 * alone_se, (alone.values, alone_se)
    assert len(contribution["series"]) == 8 and all(
        0.5 * STRAIN_NOISE < sd < 2 * STRAIN_NOISE for sd in contribution["noise_sd"].values()
    ), contribution["noise_sd"]
    assert "narrow the 95 % interval of compliance_mm" in strain_sentence(
        contribution, "base_compliance"
    )

    # the stored runs keep their strains
    write_fe_runs(tmp_path / "runs.h5", problem.trajectories, candidates, Meta())
    stored = read_fe_runs(tmp_path / "runs.h5")
    for case, model in problem.trajectories.items():
        for at in (parameter["value"], 1.0, 0.0):
            np.testing.assert_array_equal(
                stored[case].strain_at("base_compliance", at),
                model.strain_at("base_compliance", at),
            )


def test_the_registration_draws_are_the_strains_model_error(tube_phantom, tube_truth, tmp_path):
    """A strain file's draws of the registration's error (:mod:`cardiocal.imaging.
    registration_error`) become the strain series' model-error sources "registration_<k>", the
    columns of each series' covariance root at the solver's steps (at the frames the steps hit,
    their squares sum to the covariance's diagonal); the markers get none; the JSON's summary
    counts the draws; the stored runs keep them."""
    from cardiocal.discrepancy.phantom_fe import model_error_summary
    from cardiocal.imaging.registration_error import covariance_roots

    frames = np.arange(20) * 0.05
    rng = np.random.default_rng(5)
    draws = [
        {name: np.cumsum(rng.normal(0.0, 0.002, (frames.size, 3)), axis=0) for name in "AB"}
        for _ in range(3)
    ]
    for draw in draws:
        for name in "AB":
            draw[name][0] = 0.0  # the reference frame
    model = CaseModel(
        tube_phantom,
        truth_motion_table(tube_truth, "A"),
        references(),
        MU_KPA,
        STEP_S,
        OPTIONS,
        candidates=("base_compliance",),
        strain_points=sector_points(),
        registration_error=(frames, draws),
    )
    traj = model.solve_baseline()
    assert traj.model_error_mm == {}
    assert sorted(traj.strain_model_error) == sorted(f"registration_{k}" for k in range(20))
    on_frames = np.isin(np.round(traj.time_s, 9), np.round(frames, 9))
    at = np.isin(np.round(frames, 9), np.round(traj.time_s[on_frames], 9))
    assert on_frames.sum() >= 10
    for j, name in enumerate("AB"):
        for c in range(3):
            root = covariance_roots(np.array([d[name][:, c] for d in draws]))
            diagonal = sum(e[on_frames, j, c] ** 2 for e in traj.strain_model_error.values())
            np.testing.assert_allclose(diagonal, np.sum(root**2, axis=1)[at], atol=1e-12)
    summary = model_error_summary({"A": model})
    entry = summary["sources"]["registration"]
    assert entry["draws"] == 3 and entry["largest_marker_error_mm"] == {}
    assert entry["largest_strain_error"]["A"]["sectorA"]["Ezz"] > 0
    candidates = {"base_compliance": CANDIDATES["base_compliance"]}
    write_fe_runs(tmp_path / "runs.h5", {"A": traj}, candidates, Meta())
    stored = read_fe_runs(tmp_path / "runs.h5")["A"]
    assert stored.model_error_mm == {}
    for source, error in traj.strain_model_error.items():
        np.testing.assert_array_equal(stored.strain_model_error[source], error)


def test_a_sector_outside_the_mesh_names_the_strain_file(tube_phantom, tube_truth):
    from cardiocal.discrepancy.phantom import simulate_variant

    run = simulate_variant(
        tube_phantom,
        truth_motion_table(tube_truth, "A"),
        references(),
        None,
        0.0,
        MU_KPA,
        0.5,
        OPTIONS,
    )
    outside = {"A": sector_points()["A"] + np.array([[30.0], [0.0], [0.0]])}
    with pytest.raises(
        InputError, match=r"^results/strain/case_A.h5: sectors/A/reference_points_mm: only 0 of its"
    ):
        locate_sectors(run.solution, outside, "results/strain/case_A.h5")


def _store(time_s: np.ndarray, noise: float = 0.003) -> SectorStrains:
    rng = np.random.default_rng(0)
    ramp = {
        "A": {
            c: np.linspace(0.0, 0.1, time_s.size) + noise * rng.standard_normal(time_s.size)
            for c in COMPONENTS
        }
    }
    return SectorStrains(time_s, ramp, ramp, {"A": np.zeros((3, 4))})


def test_the_witness_keeps_the_frames_after_the_reference_up_to_the_last_frame():
    shipped_frames = np.arange(20) * 0.05  # 0.95 is 0.9500000000000001 in floating point
    (series,) = StrainWitness(("Ezz",), 0.95).measured(_store(shipped_frames))
    np.testing.assert_allclose(series.time_s, np.arange(1, 20) * 0.05)
    assert series.name == "sectorA_Ezz"
    source = "results/strain/case_A.h5"
    with pytest.raises(
        InputError,
        match=(
            r"^results/strain/case_A.h5: time_s: 2 frames after the reference up to last_frame_s = "
            r"0.1 s; at least 5"
        ),
    ):
        StrainWitness(("Ezz",), 0.1).measured(_store(shipped_frames), source)
    with pytest.raises(
        InputError,
        match=(
            r"^results/strain/case_A.h5: time_s: frame time 0.55 s after the end of the case's "
            r"cycle, 0.5 s"
        ),
    ):
        StrainWitness(("Ezz",), 1.0).measured(_store(shipped_frames), source, cycle_end_s=0.5)
    with pytest.raises(
        InputError,
        match=(
            r"^results/strain/case_A.h5: time_s: the reference frame is at 0.02 s, not at the "
            r"case's rest state, 0 s"
        ),
    ):
        StrainWitness(("Ezz",), 1.0).measured(_store(shipped_frames + 0.02), source)
    with pytest.raises(
        InputError,
        match=r"^results/strain/case_A.h5: bsdir/A/Ezz: no noise in its second differences",
    ):
        StrainWitness(("Ezz",), 1.0).measured(_store(shipped_frames, noise=0.0), source)


@pytest.mark.parametrize(
    "section",
    [
        {"components": ["Ett"], "last_frame_s": 1.0},
        {"components": ["Ezz"], "last_frame_s": 0.0},
        {"components": ["Ezz", "Ezz"], "last_frame_s": 1.0},
    ],
)
def test_bad_witness_settings_name_the_config_key(section):
    with pytest.raises(
        InputError, match=r"^config/config.yaml: discrepancy_phantom.strain_witness: "
    ):
        StrainWitness.from_config(section, "config/config.yaml")


#: seeds of the strain witness's coverage study (benchmarks/discrepancy_coverage.py --family
#: phantom_strain)
COVERAGE_SEEDS = range(9300, 9332)  # 9316-9331 drawn after the mesh and geometry terms were fixed
STRAIN_COVERAGE_NOISE = (
    0.005  # the shipped BSDIR sector strains' second-difference SDs: 0.004-0.008
)


def radially_scaled_tube(mesh, references_mm: dict, radial_scale: float) -> GeometryError:
    """The stage's tube and its markers' material points scaled about the axis by
    1 + ``radial_scale``: the geometry term's moved geometry (the studies know the markers' points,
    so they are scaled, not found again as the workflow's ``phantom_fe.radially_scaled`` does)."""
    factor = np.array([1 + radial_scale] * 2 + [1.0])
    return GeometryError(
        mesh.scaled(tuple(factor)), {m: r * factor for m, r in references_mm.items()}
    )


def drawn_compliance_truth(seed: int):
    """The coverage case's truth (:func:`cardiocal.synth.phantom_effects.draw_compliance_case`):
    the drawn effect and its base support (a fixed base when its compliance is 0)."""
    from cardiocal.synth.phantom_effects import draw_compliance_case

    effect = draw_compliance_case(seed)
    mu = effect.tissue.shear_modulus_kpa
    base = BaseSupport() if effect.truth_value == 0 else BaseSupport(mu / effect.truth_value)
    return effect, base


def fitted_compliance(seed: int, models: dict, markers: dict, strains: dict):
    """The stage's fit of ``base_compliance`` alone to the markers and strains: the analysis, its
    problem, its settings and the candidate's ranking entry."""
    candidates = {"base_compliance": CANDIDATES["base_compliance"]}
    settings = Settings(bootstrap_samples=200, seed=seed, min_gain_percent=2.0)
    analysis, problem = analyse_on_fe(
        models, markers, candidates, settings, RefineSettings(), workers=1, measured_strain=strains
    )
    (entry,) = [e for e in analysis.ranking if e["name"] == "base_compliance"]
    return analysis, problem, settings, entry


def strain_coverage_case(
    seed: int,
    truth_mesh,
    stage_mesh,
    truth_config: dict,
    geometry_error: bool = True,
    refined_stage_mesh=None,
    mesh_error_settings: dict | None = None,
    geometry_radial_scale: float = 0.0,
    segmented_in: Path | None = None,
) -> dict:
    """One coverage case of the compliance interval with the strains as a witness: the truth on the
    6 mm tube (the gel's mu and its spring bed drawn by
    :func:`cardiocal.synth.phantom_effects.draw_compliance_case`; every fourth seed a fixed base),
    markers at 200 frames/s with 0.05 mm of noise and an unknown rest position, the two sectors'
    Ezz and Erz at 19 tagged frames with 0.005 of noise, two cases (the tube truth's drives A and
    B); the stage (``base_compliance`` alone, rigid apex bond) on the 8 mm tube scaled about its
    axis by 1 + :func:`tests.phantom.hidden_phantom.radial_error`, its markers moved with it, the
    sectors at the image's coordinates. The row holds the interval with the strains and on the
    markers alone. Without ``geometry_error`` the stage's tube is not scaled: what is left of the
    model error is the stage's coarser mesh (the truth's bond is rigid too). With
    ``refined_stage_mesh`` (the stage's tube refined as ``mesh_error_settings``, a
    ``discrepancy_phantom.mesh_error`` section, says; scaled alike) every series is whitened
    against its mesh error, and with ``geometry_radial_scale`` > 0 against the change on its tube
    scaled by that much more, its markers moved with it
    (:class:`~cardiocal.discrepancy.phantom_fe.MeshError`,
    :class:`~cardiocal.discrepancy.phantom_fe.GeometryError`). With ``segmented_in`` (a folder)
    the stage's tubes and markers are fitted to the case's own segmentation of the tube's image
    instead of scaled (:func:`tests.phantom.segmented_tube.segmented_walls`, its stack written
    there)."""
    import time

    from .hidden_phantom import radial_error

    start = time.perf_counter()
    effect, base = drawn_compliance_truth(seed)
    scale = 1.0 + radial_error(seed) if geometry_error and segmented_in is None else 1.0
    stage_mesh, refined_stage_mesh = (
        None if m is None else m.scaled((scale, scale, 1.0))
        for m in (stage_mesh, refined_stage_mesh)
    )
    stage_references = {m: r * np.array([scale, scale, 1.0]) for m, r in references().items()}
    geometry: dict = {"radial_error": scale - 1.0}
    if segmented_in is not None:
        walls = segmented_walls(seed, segmented_in)
        stage_mesh, refined_stage_mesh = (
            None if m is None else walls.fitted(m) for m in (stage_mesh, refined_stage_mesh)
        )
        stage_references = {m: walls.moved(r[:, None])[:, 0] for m, r in stage_references.items()}
        geometry = walls_error(walls, seed)
    markers, strains, models = {}, {}, {}
    for case, draw in (("A", 1), ("B", 2)):
        motion = truth_motion_table(truth_config, case)
        run = simulate_cycle(
            truth_mesh,
            NeoHookean(effect.tissue.shear_modulus_kpa),
            motion,
            base,
            references(),
            STEP_S,
            OPTIONS,
        )
        markers[case], strains[case] = measured_of(
            run, np.random.default_rng([seed, draw]), STRAIN_COVERAGE_NOISE
        )
        models[case] = CaseModel(
            stage_mesh,
            motion,
            stage_references,
            MU_KPA,
            STEP_S,
            OPTIONS,
            strain_points=sector_points(),
            mesh_error=None
            if refined_stage_mesh is None
            else MeshError(
                refined_stage_mesh,
                mesh_error_settings["refinement"],
                mesh_error_settings["order"],
            ),
            geometry_error=radially_scaled_tube(stage_mesh, stage_references, geometry_radial_scale)
            if geometry_radial_scale > 0
            else None,
        )
    analysis, problem, settings, entry = fitted_compliance(seed, models, markers, strains)
    markers_only = problem.without_strains()
    contribution = strain_contribution(
        analysis,
        analyse(
            markers_only, settings, library=lambda series: discovery_library(markers_only, series)
        ),
        problem,
    )
    row = coverage_row(
        seed,
        effect,
        analysis,
        entry,
        start,
        **geometry,
        mesh_error=refined_stage_mesh is not None,
        geometry_radial_scale=geometry_radial_scale,
    )
    if entry.get("fitted"):
        alone = contribution["candidates"]["base_compliance"]["markers_only"]
        row.update(
            markers_only_ci95_mm=alone["ci95"],
            markers_only_covered=bool(alone["ci95"][0] <= effect.truth_value <= alone["ci95"][1]),
            width_ratio=contribution["candidates"]["base_compliance"]["width_ratio"],
        )
    return row


@pytest.mark.slow
@pytest.mark.parametrize("seed", COVERAGE_SEEDS)
def test_strain_witness_coverage_seed(
    seed, truth_meshes, tube_phantom, tube_phantom_refined, tube_truth, record_property
):
    row = strain_coverage_case(
        seed,
        truth_meshes.fixed,
        tube_phantom,
        tube_truth,
        refined_stage_mesh=tube_phantom_refined,
        mesh_error_settings=STUDY_MESH_ERROR,
        geometry_radial_scale=STUDY_GEOMETRY_RADIAL_SCALE,
    )
    _record(row, record_property)


@pytest.mark.slow
@pytest.mark.parametrize("seed", COVERAGE_SEEDS)
def test_strain_witness_coverage_exact_geometry_seed(
    seed, truth_meshes, tube_phantom, tube_phantom_refined, tube_truth, record_property
):
    """The same cases with the stage's tube unscaled (benchmarks/discrepancy_coverage.py --family
    phantom_strain_exact_geometry): what is left is the mesh's error, which the strains' mesh-error
    term must carry."""
    row = strain_coverage_case(
        seed,
        truth_meshes.fixed,
        tube_phantom,
        tube_truth,
        geometry_error=False,
        refined_stage_mesh=tube_phantom_refined,
        mesh_error_settings=STUDY_MESH_ERROR,
        geometry_radial_scale=STUDY_GEOMETRY_RADIAL_SCALE,
    )
    _record(row, record_property)


def _record(row: dict, record_property) -> None:
    import json

    record_property(
        "case",
        json.loads(
            json.dumps(row, default=lambda value: value.item() if hasattr(value, "item") else value)
        ),
    )
    assert "ci95_mm" in row, (
        row
    )  # the compliance was fitted (the coverage itself is the benchmark's)


@pytest.mark.slow
@pytest.mark.parametrize("seed", COVERAGE_SEEDS)
def test_strain_witness_coverage_segmented_seed(
    seed, truth_meshes, tube_phantom, tube_phantom_refined, tube_truth, tmp_path, record_property
):
    """The same cases with the stage's tube fitted to each case's own segmented image of the tube
    (benchmarks/discrepancy_coverage.py --family phantom_strain_segmented): a geometry error that
    the stage's radial geometry term did not write."""
    row = strain_coverage_case(
        seed,
        truth_meshes.fixed,
        tube_phantom,
        tube_truth,
        refined_stage_mesh=tube_phantom_refined,
        mesh_error_settings=STUDY_MESH_ERROR,
        geometry_radial_scale=STUDY_GEOMETRY_RADIAL_SCALE,
        segmented_in=tmp_path,
    )
    _record(row, record_property)


#: the tube's tagged slice y = 0 (c1 = x, c2 = z) at the shipped scanner's 1.4 mm pixel, its frames
#: and tags (the shipped protocol's), and its two sectors (sector_points' regions) as polygons
TUBE_SLICE = SliceGrid((36, 36), (1.4, 1.4), (-24.5 + 0.7, -46.0 + 0.7))
TUBE_FRAMES_S = np.arange(20) * 0.05
TUBE_TAGS = TagSettings(noise_sd=0.03)
TUBE_SECTORS = {
    "A": [[11.5, -14.5], [18.5, -14.5], [18.5, -6.5], [11.5, -6.5]],
    "B": [[-18.5, -28.5], [-11.5, -28.5], [-11.5, -20.5], [-18.5, -20.5]],
}
#: the registered-strain study's noise draws of the registration's error, and its seeds
REGISTERED_DRAWS = 4
REGISTERED_COVERAGE_SEEDS = range(9300, 9316)


def with_rest(solution):
    """``solution`` with its rest state (t = 0, no displacement) first, as the workflow's stored
    FE states have it: the tagged series' reference frame."""
    rest = np.zeros((1,) + solution.displacement_mm.shape[1:])
    return dataclasses.replace(
        solution,
        times=np.concatenate([[0.0], solution.times]),
        displacement_mm=np.concatenate([rest, solution.displacement_mm]),
    )


def tube_series(solution, rng: np.random.Generator, frames: np.ndarray | None = None):
    """The tube slice's tagged series of ``solution``'s motion (its section the tissue), rendered
    with :data:`TUBE_TAGS` and ``rng``'s noise (``frames`` given: that series)."""
    from cardiocal.imaging.registration_error import model_slice_motion, model_tissue
    from cardiocal.imaging.tagged_io import TaggedSeries

    axes = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    blank = np.zeros((TUBE_FRAMES_S.size,) + TUBE_SLICE.shape, np.float32)
    series = TaggedSeries(blank, TUBE_FRAMES_S, TUBE_SLICE, np.zeros(3), axes, Path("tube.h5"))
    if frames is None:
        field_at, inside = model_slice_motion(solution, series)
        tissue = model_tissue(solution, series, inside, TUBE_TAGS.supersample)
        frames = np.stack(
            [
                render_tagged_frame(
                    TUBE_SLICE, float(t), field_at(float(t)), tissue, TUBE_TAGS, rng
                )
                for t in TUBE_FRAMES_S
            ]
        ).astype(np.float32)
    return dataclasses.replace(series, frames=frames)


def registered_strain_case(
    seed: int,
    truth_mesh,
    stage_mesh,
    truth_config: dict,
    refined_stage_mesh,
    mesh_error_settings: dict,
    geometry_radial_scale: float,
    registration_error: bool = True,
) -> dict:
    """A coverage case of the compliance interval whose strains are *registered*: the truth's
    slice motion (as :func:`strain_coverage_case`'s truth) rendered as a tagged series of the
    tube's slice (:data:`TUBE_SLICE`, the shipped protocol's tags, fading and noise) and
    registered with the shipped BSDIR settings at one grid placement; the stage (the 8 mm tube
    scaled by the case's radial error, its mesh and geometry terms) fits the markers and the
    sectors' Ezz and Erz, with the registration's error estimated on its own baseline motion in
    :data:`REGISTERED_DRAWS` draws (none without ``registration_error``). The stage's steps are the
    frames' 0.05 s."""
    import time

    from cardiocal.imaging.bsdir import bsdir_strain, sector_reference_points
    from cardiocal.imaging.registration import BsdirSettings
    from cardiocal.imaging.registration_error import (
        RegistrationErrorSettings,
    )
    from cardiocal.imaging.registration_error import (
        registration_error as estimate,
    )
    from cardiocal.imaging.strain import polygon_mask

    from .hidden_phantom import radial_error

    start = time.perf_counter()
    config = yaml.safe_load((Path(__file__).parents[2] / "config" / "config.yaml").read_text())
    bsdir = dataclasses.replace(
        BsdirSettings.from_config(config["strain"]["bsdir"]), grid_shifts=(0.0,)
    )
    effect, base = drawn_compliance_truth(seed)
    scale = 1.0 + radial_error(seed)
    mesh, refined = (m.scaled((scale, scale, 1.0)) for m in (stage_mesh, refined_stage_mesh))
    stage_references = {m: r * np.array([scale, scale, 1.0]) for m, r in references().items()}
    masks = {name: polygon_mask(TUBE_SLICE, np.array(p)) for name, p in TUBE_SECTORS.items()}
    step_s = 0.05
    markers, strains, models = {}, {}, {}
    for case, draw in (("A", 1), ("B", 2)):
        motion = truth_motion_table(truth_config, case)
        run = simulate_cycle(
            truth_mesh,
            NeoHookean(effect.tissue.shear_modulus_kpa),
            motion,
            base,
            references(),
            step_s,
            OPTIONS,
        )
        rng = np.random.default_rng([seed, draw])
        markers[case], _ = measured_of(run, rng, STRAIN_COVERAGE_NOISE)
        series = tube_series(with_rest(run.solution), np.random.default_rng([seed, draw, 7]))
        registered = bsdir_strain(series, masks, bsdir).sector_strain
        strains[case] = [
            MeasuredStrain(name, c, TUBE_FRAMES_S[1:], registered[name][c][1:])
            for name in masks
            for c in ("Ezz", "Erz")
        ]
        points = {name: sector_reference_points(series, m) for name, m in masks.items()}
        errors = None
        if registration_error:
            baseline = simulate_cycle(
                mesh, NeoHookean(MU_KPA), motion, BaseSupport(), stage_references, step_s, OPTIONS
            )
            draws = estimate(
                with_rest(baseline.solution),
                series,
                masks,
                bsdir,
                RegistrationErrorSettings(draws=REGISTERED_DRAWS, seed=seed),
            )
            errors = (
                TUBE_FRAMES_S,
                [{n: np.stack([d[n][c] for c in COMPONENTS], axis=-1) for n in d} for d in draws],
            )
        models[case] = CaseModel(
            mesh,
            motion,
            stage_references,
            MU_KPA,
            step_s,
            OPTIONS,
            strain_points=dict(sorted(points.items())),
            mesh_error=MeshError(
                refined, mesh_error_settings["refinement"], mesh_error_settings["order"]
            ),
            geometry_error=radially_scaled_tube(mesh, stage_references, geometry_radial_scale),
            registration_error=errors,
        )
    analysis, _, _, entry = fitted_compliance(seed, models, markers, strains)
    return coverage_row(
        seed,
        effect,
        analysis,
        entry,
        start,
        radial_error=scale - 1.0,
        registration_error=registration_error,
    )


@pytest.mark.slow
@pytest.mark.parametrize("seed", REGISTERED_COVERAGE_SEEDS)
def test_registered_strain_coverage_seed(
    seed, truth_meshes, tube_phantom, tube_phantom_refined, tube_truth, record_property
):
    """benchmarks/discrepancy_coverage.py --family phantom_registered_strain: the strains are
    registered from rendered tagged images, with the registration's error term."""
    row = registered_strain_case(
        seed,
        truth_meshes.fixed,
        tube_phantom,
        tube_truth,
        tube_phantom_refined,
        STUDY_MESH_ERROR,
        STUDY_GEOMETRY_RADIAL_SCALE,
    )
    _record(row, record_property)


@pytest.mark.slow
@pytest.mark.parametrize("seed", REGISTERED_COVERAGE_SEEDS)
def test_registered_strain_coverage_without_its_term_seed(
    seed, truth_meshes, tube_phantom, tube_phantom_refined, tube_truth, record_property
):
    """The same cases without the registration's error term (--family
    phantom_registered_strain_without_term): what the term does."""
    row = registered_strain_case(
        seed,
        truth_meshes.fixed,
        tube_phantom,
        tube_truth,
        tube_phantom_refined,
        STUDY_MESH_ERROR,
        STUDY_GEOMETRY_RADIAL_SCALE,
        registration_error=False,
    )
    _record(row, record_property)
