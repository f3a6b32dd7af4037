# Truth model of the digital phantom (the answer key). `cardiocal synth` reads it; the workflow never does.
seed: 20140317

# Phantom coordinates (mm): base plane z = 0 (fixed in the paper's model), long axis along z,
# the phantom occupies z < 0, the apex plane is the disk z = apex_plane.centre_mm[2].
# Extension of the phantom is w < 0 (paper Fig 6: w = -22 mm).
apex_plane:
  centre_mm: [0.0, 0.0, -70.0]
  radius_mm: 12.0
