"""Rule discrepancy_phantom: residuals, candidate ranking, the named cause and the held-out gain."""

import numpy as np

from cardiocal.discrepancy.fe_runs_store import write_fe_runs
from cardiocal.discrepancy.phantom import (
    StrainWitness,
    analysis_settings,
    discovery_library,
    marker_jackknife,
    phantom_candidates,
    sentence,
    strain_contribution,
    strain_sentence,
)
from cardiocal.discrepancy.phantom_fe import (
    RefineSettings,
    analyse_on_fe,
    case_model,
    fe_runs,
    mesh_error_of,
    model_error_sentence,
    model_error_summary,
)
from cardiocal.discrepancy.report_store import write_discrepancy
from cardiocal.discrepancy.selection import analyse
from cardiocal.imaging.strain_store import SectorStrains
from cardiocal.io import Meta
from cardiocal.io.scriptlog import log_to
from cardiocal.mesh import load_phantom_mesh
from cardiocal.motion import read_apex_motion
from cardiocal.phantom.compare_store import read_marker_comparison
from cardiocal.phantom.marker_store import read_screened_markers
from cardiocal.phantom.stage import PhantomSettings
from cardiocal.plots.discrepancy_phantom import plot_residuals

snakemake = globals()["snakemake"]
log = log_to(snakemake.log[0])
cases = list(snakemake.params.cases)
mesh, _ = load_phantom_mesh(snakemake.input.mesh)
settings = PhantomSettings.from_params(snakemake.params.fe, snakemake.params.apex_marker)
witness = StrainWitness.from_config(snakemake.params.strain_witness, snakemake.params.configfiles)
strain_files = dict(zip(snakemake.params.strain_cases, snakemake.input.strain, strict=True))
mesh_error = mesh_error_of(
    snakemake.params.mesh_error,
    load_phantom_mesh(snakemake.input.refined_mesh)[0]
    if snakemake.params.mesh_error["refine"]
    else None,
)
models, measured, measured_strain = {}, {}, {}
for index, case in enumerate(cases):
    screened = read_screened_markers(snakemake.input.markers[index])
    motion = read_apex_motion(snakemake.input.motion[index])
    strains = SectorStrains.read(strain_files[case]) if case in strain_files else None
    models[case], measured[case] = case_model(
        mesh,
        motion,
        screened,
        settings,
        float(snakemake.params.time_step_s),
        strains,
        strain_files.get(case),
        mesh_error,
        float(snakemake.params.geometry_error["radial_scale"]),
    )
    if strains is not None:
        measured_strain[case] = witness.measured(
            strains, strain_files[case], float(motion.time_s[0]), float(motion.time_s[-1])
        )
section = dict(snakemake.params.analysis)
settings_analysis = analysis_settings(section, snakemake.params.configfiles)
candidates = phantom_candidates(section["candidates"], snakemake.params.configfiles)
refine = RefineSettings.from_config(snakemake.params.fe_runs, snakemake.params.configfiles)
analysis, problem = analyse_on_fe(
    models,
    measured,
    candidates,
    settings_analysis,
    refine,
    workers=snakemake.threads,
    measured_strain=measured_strain,
)
contribution = None
if measured_strain:  # the markers alone on the same FE runs: what the strains add
    markers_only = problem.without_strains()
    contribution = strain_contribution(
        analysis,
        analyse(
            markers_only,
            settings_analysis,
            library=lambda series: discovery_library(markers_only, series),
        ),
        problem,
    )
jackknife = marker_jackknife(problem, analysis, settings_analysis)
underestimate = {}
for path in snakemake.input.compare:
    for marker, value in read_marker_comparison(path)["w_peak_underestimate_mm"].items():
        underestimate.setdefault(marker, []).append(value)
mean_underestimate = {marker: float(np.mean(values)) for marker, values in underestimate.items()}
payload = analysis.as_dict()
payload["fe_runs"] = fe_runs(models)
payload["model_error"] = model_error_summary(models)
best = analysis.cause if analysis.extended is not None else analysis.best_explained_fraction()[0]
payload["sentence"] = (
    sentence(
        analysis,
        settings.shear_modulus_kpa,
        mean_underestimate,
        jackknife,
        payload["fe_runs"]["baseline_folds"],
    )
    + strain_sentence(contribution, best)
    + model_error_sentence(payload["model_error"])
)
payload["strain_witness"] = contribution
payload["extension_marker_jackknife"] = jackknife
payload["w_peak_underestimate_mm"] = mean_underestimate
params = {
    "analysis": snakemake.params.analysis,
    "fe": snakemake.params.fe,
    "time_step_s": snakemake.params.time_step_s,
    "fe_runs": snakemake.params.fe_runs,
    "strain_witness": snakemake.params.strain_witness,
    "mesh_error": snakemake.params.mesh_error,
    "geometry_error": snakemake.params.geometry_error,
    "library": snakemake.params.library,
}
meta = Meta(params=params, inputs=tuple(snakemake.input))
write_fe_runs(snakemake.output.fe_runs, problem.trajectories, candidates, meta)
write_discrepancy(snakemake.output.json, payload, meta)
plot_residuals(snakemake.output.figure, problem, analysis, payload["sentence"])
log.info("%s", payload["sentence"])
