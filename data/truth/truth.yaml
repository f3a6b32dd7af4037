# Truth model of the digital phantom (the answer key). `cardiocal synth` reads it; the workflow never does.
seed: 20140317

# Phantom coordinates (mm): base plane z = 0 (fixed in the paper's model), long axis along z,
# the phantom occupies z < 0, the apex plane is the disk z = apex_plane.centre_mm[2].
# Extension of the phantom is w < 0 (paper Fig 6: w = -22 mm).
apex_plane:
  centre_mm: [0.0, 0.0, -70.0]
  radius_mm: 12.0

# Truth motion of the apex plane (Zhu 2014, Figs 3-4): periodic cubic splines through keyframes of
# a normalised shape, scaled so the extreme |w| and theta are the paper's values.
apex_motion:
  period_s: 1.0
  apex_marker: 5
  keyframes_t_s: [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
  cases:
    A:
      w_shape:     [0.0, -0.04, -0.30, -0.78, -1.0, -0.80, -0.45, -0.20, -0.07, -0.02, 0.0]
      theta_shape: [0.0, 0.06, 0.32, 0.72, 0.97, 0.90, 0.58, 0.30, 0.12, 0.03, 0.0]
      w_extreme_mm: -22.0
      theta_extreme_deg: 22.6
    B:
      w_shape:     [0.0, 0.16, 0.12, -0.40, -0.95, -0.85, -0.50, -0.22, -0.08, -0.02, 0.0]
      theta_shape: [0.0, 0.10, 0.40, 0.80, 1.0, 0.86, 0.55, 0.28, 0.10, 0.02, 0.0]
      w_extreme_mm: -22.0
      theta_extreme_deg: 38.7

# The camera rig and its imperfections. `rig` is what the lab's calibration gives (written to
# data/raw/markers/cameras.yaml); the rest is how the tracker's output is degraded.
cameras:
  frame_rate_hz: 100
  pixel_noise_px: 0.5
  drop_fraction: 0.03
  outlier_fraction: 0.015
  outlier_offset_px: [8.0, 25.0]
  rig:
    top:                      # looks down the phantom's x axis: sees v (y) and w (z)
      scale_mm_per_px: 0.2
      origin_px: [40.0, 240.0]
      image_x_axis: "-z"
      image_y_axis: "-y"
    side:                     # looks along the phantom's y axis: sees u (x) and w (z)
      scale_mm_per_px: 0.2
      origin_px: [40.0, 240.0]
      image_x_axis: "-z"
      image_y_axis: "-x"
