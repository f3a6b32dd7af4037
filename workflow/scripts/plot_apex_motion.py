"""Rule plot_apex_motion: the Fig 3-4 analogue of one case."""

from cardiocal.io.scriptlog import log_to
from cardiocal.motion.store import read_apex_motion_fit
from cardiocal.plots.motion import plot_apex_motion

snakemake = globals()["snakemake"]
log_to(snakemake.log[0])
plot_apex_motion(
    snakemake.output.figure,
    read_apex_motion_fit(snakemake.input.motion),
    snakemake.wildcards.case,
)
