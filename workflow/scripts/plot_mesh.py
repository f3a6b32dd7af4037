"""Rule plot_mesh: MRI slices with the segmentation contour; 3D view of the mesh coloured by tag."""

import SimpleITK as sitk

from cardiocal.imaging.segment import read_stack
from cardiocal.io.scriptlog import log_to
from cardiocal.mesh.figures import plot_mesh_tags, plot_segmentation_slices
from cardiocal.mesh.store import PhantomMesh

snakemake = globals()["snakemake"]
log_to(snakemake.log[0])
mesh = PhantomMesh.read_h5(snakemake.input.mesh)
mask = (
    sitk.GetArrayFromImage(sitk.ReadImage(str(snakemake.input.mask[0])))
    if len(snakemake.input.mask)
    else None
)
plot_segmentation_slices(read_stack(snakemake.input.stack), mesh, snakemake.output.slices, mask)
plot_mesh_tags(mesh, snakemake.output.tags)
