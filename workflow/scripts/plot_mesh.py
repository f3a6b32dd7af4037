"""Rule plot_mesh: MRI slices with the segmentation contour; 3D view of the mesh coloured by tag."""

from cardiocal.io.scriptlog import log_to
from cardiocal.mesh.figures import plot_mesh_tags, plot_segmentation_slices

snakemake = globals()["snakemake"]
log_to(snakemake.log[0])
mask = snakemake.input.mask[0] if len(snakemake.input.mask) else None
plot_segmentation_slices(snakemake.input.stack, snakemake.input.mesh, snakemake.output.slices, mask)
plot_mesh_tags(snakemake.input.mesh, snakemake.output.tags)
