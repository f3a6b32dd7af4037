"""Rule plot_fiber: the Fig 3 analogue (strain and tension against time, Hill curves)."""

from cardiocal.calibrate.fiber_store import FiberCalibrationRecord
from cardiocal.io.scriptlog import log_to
from cardiocal.plots.fiber import plot_fiber_calibration, plot_hill_curve

snakemake = globals()["snakemake"]
log_to(snakemake.log[0])
record = FiberCalibrationRecord.read(snakemake.input.h5, snakemake.input.json)
plot_fiber_calibration(snakemake.output.traces, record)
plot_hill_curve(snakemake.output.hill, record.summary["hill_curve"])
