"""Rule fit_apex_motion: camera marker tracks -> fitted w(t), theta(t) of the apex plane."""

from cardiocal.io.scriptlog import log_to
from cardiocal.motion import run_fit_apex_motion

snakemake = globals()["snakemake"]
log = log_to(snakemake.log[0])
params = {
    key: snakemake.params[key]
    for key in ("apex_marker", "w_cameras", "cycle_period_s", "grid_step_s", "spline", "library")
}
motion = run_fit_apex_motion(
    snakemake.input.tracks,
    snakemake.input.cameras,
    snakemake.output.motion,
    snakemake.wildcards.case,
    params,
)
for name, signal in (("w (mm)", motion.w), ("theta (rad)", motion.theta)):
    log.info(
        "%s: residual rms %.4g, %d outliers of %d points",
        name,
        signal.fit.residual_rms,
        (~signal.inlier).sum(),
        signal.inlier.size,
    )
