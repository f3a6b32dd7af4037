"""Rule discrepancy_phantom: residuals, candidate ranking, the named cause and the held-out gain."""

import json

import numpy as np

from cardiocal.discrepancy import analyse
from cardiocal.discrepancy.phantom import PhantomProblem, analysis_settings, discovery_library, marker_jackknife, measured_for_case, phantom_candidates, read_sweep, sentence
from cardiocal.io import Meta, write_json
from cardiocal.io.scriptlog import log_to
from cardiocal.mesh import load_phantom_mesh
from cardiocal.phantom.stage import PhantomSettings
from cardiocal.plots.discrepancy_phantom import plot_residuals

snakemake = globals()["snakemake"]
log = log_to(snakemake.log[0])
cases = list(snakemake.params.cases)
points = list(snakemake.params.points)
mesh, _ = load_phantom_mesh(snakemake.input.mesh)
settings = PhantomSettings.from_params(snakemake.params.fe, snakemake.params.apex_marker)
trajectories, measured = {}, {}
for index, case in enumerate(cases):
    _, measured[case] = measured_for_case(mesh, snakemake.input.tracks[index], snakemake.input.cameras, settings)
    trajectories[case] = read_sweep(snakemake.input.sweep[index * len(points) : (index + 1) * len(points)])
section = dict(snakemake.params.analysis)
settings_analysis = analysis_settings(section, snakemake.params.configfiles)
problem = PhantomProblem(trajectories, measured, phantom_candidates(section["candidates"], snakemake.params.configfiles))
analysis = analyse(problem, settings_analysis, library=lambda series: discovery_library(problem, series))
jackknife = marker_jackknife(problem, analysis, settings_analysis)
underestimate = {}
for path in snakemake.input.compare:
    for marker, value in json.loads(open(path).read())["w_peak_underestimate_mm"].items():
        underestimate.setdefault(marker, []).append(value)
mean_underestimate = {marker: float(np.mean(values)) for marker, values in underestimate.items()}
payload = analysis.as_dict()
payload["sentence"] = sentence(analysis, settings.shear_modulus_kpa, mean_underestimate, jackknife)
payload["extension_marker_jackknife"] = jackknife
payload["w_peak_underestimate_mm"] = mean_underestimate
params = {"analysis": snakemake.params.analysis, "fe": snakemake.params.fe, "points": points, "library": snakemake.params.library}
write_json(snakemake.output.json, payload, Meta(params=params, inputs=tuple(snakemake.input)))
plot_residuals(snakemake.output.figure, problem, analysis, payload["sentence"])
log.info("%s", payload["sentence"])
