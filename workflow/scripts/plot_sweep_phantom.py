"""Rule plot_sweep_phantom: summary figure of the phantom's Paramspace sweep."""

from cardiocal.discrepancy.phantom import read_sweep
from cardiocal.discrepancy.report_store import read_discrepancy
from cardiocal.io.scriptlog import log_to
from cardiocal.plots.sweep_phantom import plot_phantom_sweep

snakemake = globals()["snakemake"]
log = log_to(snakemake.log[0])
cases, points = snakemake.params.cases, snakemake.params.points
sweep = list(snakemake.input.sweep)
trajectories = {
    case: read_sweep(sweep[i * len(points) : (i + 1) * len(points)]) for i, case in enumerate(cases)
}
numbers = plot_phantom_sweep(
    snakemake.output.figure, trajectories, read_discrepancy(snakemake.input.analysis)
)
log.info("sweep summary: %s", numbers)
