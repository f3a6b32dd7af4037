"""Rule summarize_findings: the report's front page, the findings in plain sentences."""

from cardiocal.findings import write_findings
from cardiocal.io.scriptlog import log_to

snakemake = globals()["snakemake"]
log = log_to(snakemake.log[0])
markers = dict(zip(snakemake.params.cases, snakemake.input.markers, strict=True))
text = write_findings(
    snakemake.input.phantom,
    snakemake.input.fiber,
    markers,
    snakemake.output.findings,
    snakemake.input.cavity0d,
)
log.info("front page: %d lines", text.count("\n"))
