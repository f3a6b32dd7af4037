"""Rule segment_mri: short-axis MRI stack -> body mask, grey-level function, summary."""

from cardiocal.io.scriptlog import log_to
from cardiocal.mesh.stage import run_segment_mri

snakemake = globals()["snakemake"]
log = log_to(snakemake.log[0])
summary = run_segment_mri(
    snakemake.input.stack,
    snakemake.output.mask,
    snakemake.output.level,
    snakemake.output.summary,
    dict(snakemake.params.segmentation),
    {
        "segmentation": dict(snakemake.params.segmentation),
        "library": dict(snakemake.params.library),
    },
)
log.info(
    "threshold %.1f, body %.2f mL, removed objects %s mL",
    summary["threshold"],
    summary["body_volume_ml"],
    summary["removed_objects_ml"],
)
