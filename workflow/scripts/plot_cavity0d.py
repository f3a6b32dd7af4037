"""Rule plot_cavity0d: the Fig 4 analogue of one parameter set."""

from cardiocal.io.scriptlog import log_to
from cardiocal.plots.cavity import plot_cavity

snakemake = globals()["snakemake"]
log_to(snakemake.log[0])
plot_cavity(snakemake.output[0], snakemake.input[0], snakemake.wildcards.set)
