"""Rule compare_markers: FE against the measured v and w of markers 1-4 (Zhu 2014, Fig 5)."""

from cardiocal.io import Meta
from cardiocal.io.scriptlog import log_to
from cardiocal.phantom.compare import marker_metrics
from cardiocal.phantom.compare_store import write_marker_comparison
from cardiocal.phantom.fe_store import PhantomCase
from cardiocal.phantom.marker_store import read_screened_markers
from cardiocal.plots.phantom import plot_markers

snakemake = globals()["snakemake"]
log = log_to(snakemake.log[0])
measured = read_screened_markers(snakemake.input.markers).components()
case = PhantomCase.read(snakemake.input.fe)
run = case.run
metrics = marker_metrics(run, measured)
metrics["volume_change_percent"] = case.volume_change_range()
params = {"library": snakemake.params.library}
write_marker_comparison(
    snakemake.output.json,
    metrics,
    Meta(params=params, inputs=(snakemake.input.fe, snakemake.input.markers)),
)
plot_markers(snakemake.output.figure, run, measured, snakemake.wildcards.case, metrics)
log.info("%s", metrics)
