"""Rule plot_cavity0d: the Fig 4 analogue of one parameter set."""

from cardiocal.io.scriptlog import log_to
from cardiocal.plots.cavity import plot_cavity
from cardiocal.reduced.cavity_store import CavityRecord

snakemake = globals()["snakemake"]
log_to(snakemake.log[0])
plot_cavity(
    snakemake.output.figure,
    CavityRecord.read(snakemake.input.h5, snakemake.input.json),
    snakemake.wildcards.set,
)
