"""Rule screen_markers: markers 1-4 of one case screened by their robust splines, with rest
positions."""

from cardiocal.io import Meta
from cardiocal.io.scriptlog import log_to
from cardiocal.motion import RobustSplineSettings
from cardiocal.phantom.marker_store import screen_raw_markers, write_screened_markers

snakemake = globals()["snakemake"]
log = log_to(snakemake.log[0])
params = {
    "markers": snakemake.params.markers,
    "spline": snakemake.params.spline,
    "library": snakemake.params.library,
}
screened = screen_raw_markers(
    snakemake.input.tracks,
    snakemake.input.cameras,
    snakemake.params.markers,
    RobustSplineSettings.from_config(snakemake.params.spline),
)
write_screened_markers(
    snakemake.output.markers,
    screened,
    snakemake.wildcards.case,
    Meta(params=params, inputs=(snakemake.input.tracks, snakemake.input.cameras)),
)
for axis in screened.axes:
    log.info(
        "marker %d %s: rest %.3f mm, robust SD %.4f mm, %d outliers of %d frames",
        axis.marker,
        axis.axis,
        axis.rest_mm,
        axis.robust_sd_mm,
        (~axis.inlier).sum(),
        axis.inlier.size,
    )
