"""Rule caption_numbers: the numbers behind each figure, as snippets the captions include."""

from cardiocal.findings import write_caption_numbers
from cardiocal.io.scriptlog import log_to

snakemake = globals()["snakemake"]
log = log_to(snakemake.log[0])
p, i = snakemake.params, snakemake.input
inputs = {
    "markers": dict(zip(p.cases, i.markers, strict=True)),
    "motion": dict(zip(p.cases, i.motion, strict=True)),
    "fe": dict(zip(p.cases, i.fe, strict=True)),
    "strain": dict(zip(p.tagged_cases, i.strain, strict=True)),
    "cavity": dict(zip(p.sets, i.cavity, strict=True)),
    "discrepancy": {
        "phantom": i.discrepancy_phantom,
        "fiber": i.discrepancy_fiber,
        "cavity0d": i.discrepancy_cavity0d,
    },
    "calibration": i.calibration,
    "pv_calibration": i.pv_calibration,
    "quality": i.quality,
    "segmentation": i.segmentation[0] if i.segmentation else None,
}
outputs = {name: path for name, path in zip(p.snippets, snakemake.output, strict=True)}
write_caption_numbers(inputs, outputs)
log.info("caption snippets: %s", sorted(outputs))
