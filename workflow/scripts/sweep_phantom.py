"""Rule sweep_phantom: one FE run of a candidate extension at one value (a Paramspace row)."""

from cardiocal.discrepancy.phantom import sweep_point
from cardiocal.io import Meta
from cardiocal.io.scriptlog import log_to
from cardiocal.mesh import load_phantom_mesh
from cardiocal.phantom.marker_store import read_screened_markers
from cardiocal.phantom.stage import PhantomSettings

snakemake = globals()["snakemake"]
log = log_to(snakemake.log[0])
point = snakemake.params.point
mesh, _ = load_phantom_mesh(snakemake.input.mesh)
settings = PhantomSettings.from_params(snakemake.params.fe, snakemake.params.apex_marker)
params = {
    "point": dict(point),
    "fe": snakemake.params.fe,
    "time_step_s": snakemake.params.time_step_s,
    "library": snakemake.params.library,
}
sweep_point(
    mesh,
    snakemake.input.motion,
    read_screened_markers(snakemake.input.markers),
    settings,
    str(point["candidate"]),
    float(point["value"]),
    snakemake.params.time_step_s,
).write(snakemake.output.sweep, Meta(params=params, inputs=tuple(snakemake.input)))
log.info("swept %s = %s for case %s", point["candidate"], point["value"], snakemake.wildcards.case)
