"""Rule build_mesh: grey-level function (or a user's mesh) -> tagged tetra10 mesh, VTU, quality
table."""

from cardiocal.io.scriptlog import log_to
from cardiocal.mesh.stage import run_build_mesh

snakemake = globals()["snakemake"]
log = log_to(snakemake.log[0])
source = snakemake.params.source
inputs = snakemake.input.user_mesh if source == "file" else snakemake.input.level
table = run_build_mesh(
    source,
    inputs,
    snakemake.output.mesh,
    snakemake.output.vtu,
    snakemake.output.quality,
    dict(snakemake.params.settings),
    dict(snakemake.params.tags),
    {k: snakemake.params[k] for k in ("source", "preset", "settings", "tags", "library")},
    threads=snakemake.threads,
)
log.info("mesh: %s", table)
