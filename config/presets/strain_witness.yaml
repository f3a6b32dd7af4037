# Overlay for the phantom discrepancy with the tagged-MRI sector strains as a second witness beside
# the markers, with the registration's own strain error in their likelihood. Use it on top of the
# main config (the target before --configfile, which takes every file name after it):
#
#   .venv/bin/snakemake --cores 2 results/strain_witness/discrepancy/phantom.json \
#       --configfile config/config.yaml config/presets/strain_witness.yaml
#
# Snakemake merges the two files key by key, this one last. Results go to their own folder, so the
# default results are kept. Rule bsdir_strain images and registers the model's motion in four
# noise draws at each grid placement (about 15 min a case instead of 3); the whole target takes
# about 20 min on 2 cores. What the strains add (key strain_witness of phantom.json), measured on
# the shipped data: docs/discrepancy.md, "The tagged-MRI strains as a second witness".
results_dir: results/strain_witness
discrepancy_phantom:
  strain_witness:
    components: [Ezz, Erz]
strain:
  registration_error:
    estimate: true
