"""Rule simulate_phantom: the mesh driven by the fitted apex motion over one cycle."""

from cardiocal.fe import write_xdmf
from cardiocal.io import Meta
from cardiocal.io.scriptlog import log_to
from cardiocal.mesh import load_phantom_mesh
from cardiocal.motion import read_apex_motion
from cardiocal.phantom.marker_store import read_screened_markers
from cardiocal.phantom.stage import PhantomSettings, case_summary, simulate_phantom_case

snakemake = globals()["snakemake"]
log = log_to(snakemake.log[0])
params = {
    "fe": snakemake.params.fe,
    "apex_marker": snakemake.params.apex_marker,
    "library": snakemake.params.library,
}
mesh, _ = load_phantom_mesh(snakemake.input.mesh)
settings = PhantomSettings.from_params(snakemake.params.fe, snakemake.params.apex_marker)
case = simulate_phantom_case(
    mesh,
    read_apex_motion(snakemake.input.motion),
    read_screened_markers(snakemake.input.markers),
    settings,
    source=str(snakemake.input.motion),
)
inputs = (snakemake.input.mesh, snakemake.input.motion, snakemake.input.markers)
case.write(snakemake.output.h5, Meta(params=params, inputs=inputs))
write_xdmf(snakemake.output.xdmf, case.run.solution)
log.info("case %s: %s", snakemake.wildcards.case, case_summary(case))
