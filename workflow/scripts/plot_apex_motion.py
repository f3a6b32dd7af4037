"""Rule plot_apex_motion: the Fig 3-4 analogue of one case."""

from cardiocal.io.scriptlog import log_to
from cardiocal.plots.motion import plot_apex_motion

snakemake = globals()["snakemake"]
log_to(snakemake.log[0])
plot_apex_motion(snakemake.output[0], snakemake.input[0], snakemake.wildcards.case)
