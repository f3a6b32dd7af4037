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
  frame_rate_hz: 200
  pixel_noise_px: 0.5
  drop_fraction: 0.03
  outlier_fraction: 0.015
  outlier_offset_px: [8.0, 25.0]
  rig:
    apex:                     # faces the apex plane along the long axis: sees u (x) and v (y)
      scale_mm_per_px: 0.2
      origin_px: [320.0, 240.0]
      image_x_axis: "+x"
      image_y_axis: "-y"
    side:                     # looks along the phantom's y axis: sees u (x) and w (z)
      scale_mm_per_px: 0.2
      origin_px: [40.0, 240.0]
      image_x_axis: "-z"
      image_y_axis: "-x"
    top:                      # looks down the phantom's x axis: sees v (y) and w (z) of markers 1-4
      scale_mm_per_px: 0.2
      origin_px: [40.0, 240.0]
      image_x_axis: "-z"
      image_y_axis: "-y"
  # which markers each camera tracks (the apex marker 5 by the apex and side cameras)
  tracks:
    apex: [5]
    side: [5]
    top: [1, 2, 3, 4]

# Bi-ventricular phantom shape (issue 4): cardiac-geometries-core's biv_ellipsoid (LV shell at the
# origin, RV shell on the +x side trimmed by the LV outer surface, uniform wall thicknesses, base
# cut at z = base_z_mm) plus the apex-plane cut at apex_plane.centre_mm[2]. The LV outer z radius
# is set so that the cut is the apex_plane disk: rz = 70 / sqrt(1 - (12/30)^2).
phantom_geometry:
  base_z_mm: 0.0
  lv_radii_mm: [30.0, 30.0, 76.3763]
  lv_wall_mm: 12.0
  rv_offset_x_mm: 15.0
  rv_radii_mm: [38.0, 32.0, 56.0]
  rv_wall_mm: 4.0

# Short-axis MRI of the phantom in its water tank (Zhu 2014 section 2: 37 slices, 1.3 x 1 x 2 mm,
# FOV 162 x 200 mm). Signals in scanner units; the slab edges of the stack lie on the base plane.
mri:
  shape_xyz: [125, 200, 37]
  spacing_mm: [1.3, 1.0, 2.0]
  first_voxel_centre_mm: [-69.6, -99.5, -71.0]
  gel_signal: 1000.0          # PVA hydrogel (shorter T1 than water: brighter on FLASH)
  water_signal: 350.0
  noise_sd: 25.0              # per quadrature channel: Rician magnitude noise
  psf_sd_voxels: 0.5          # in-plane point-spread function
  bias_amplitude: 0.12        # receive-coil inhomogeneity, about +-12 % over the field of view
  subsamples: [3, 3, 4]       # partial-volume integration points per voxel (x, y, z)
  bubbles: 6                  # air bubbles trapped in the gel (dark specks in the wall)
  bubble_radius_mm: [0.8, 1.6]
  vial_centre_mm: [-50.0, -80.0, -30.0]   # a small reference gel vial: an isolated object
  vial_radius_mm: 4.0
  vial_length_mm: 16.0
  drive_disk_radius_mm: 15.0  # plastic drive plate below the apex plane (no signal)
  drive_disk_thickness_mm: 6.0

# Papillary-muscle twitches (Caruel 2013, Figs 2-3; issue 5). The truth is the 1D fibre model with
# this law plus a preload-dependent relaxation the baseline model lacks: the active duration is
# d + delay_s_per_strain * max(reference_strain - e_p, 0), e_p = preload strain of the twitch, so
# relaxation at the low preload comes later than any one set of relaxation parameters produces.
papillary:
  specimen: {length_mm: 5.0, radius_mm: 1.3, temperature_c: 25.0}   # paper: L0 = 5 mm, R0 = 1.3 mm
  preloads_mn: {high: 10.0, low: 3.0}
  afterload_fractions: [0.15, 0.3, 0.45, 0.6, 0.8]   # of (isometric peak - preload), above the preload
  duration_s: 0.5
  sample_rate_hz: 1000
  simulation_time_step_s: 1.25e-4
  elements: 1
  density_kg_m3: 1000.0
  noise: {force_sd_mn: 0.3, length_sd_mm: 0.002}
  law:
    passive: {C0_pa: 9.0e+4, C1: 4.0e-3, C2_pa: 9.0e+4, C3: 4.0e-3, eta_pa_s: 100.0}   # paper Fig 3
    series: {Es_pa: 5.0e+6, mu_pa_s: 100.0}                                          # paper Fig 3
    crossbridge:
      k0_pa: 6.0e+4
      sigma0_pa: 2.5e+4
      n0: {strain: [0.0, 0.2, 0.4], value: [0.0, 0.55, 1.0]}
    relaxation:
      alpha_r_s: 0.12                                                                # paper Fig 3
      m0: {strain: [0.15, 0.4], value: [1.8, 1.0]}
    activation: {k_atp_per_s: 25.0, k_rs_per_s: 18.0, onset_s: 0.012, duration_s: 0.13, ramp_s: 0.002}
  preload_dependent_relaxation:
    reference_strain: 0.40
    delay_s_per_strain: 0.12

# The truth run (issue 7): the FE solver on the exact shape, finer than the workflow's default mesh,
# driven by the truth apex motion, with what the default model lacks: the base plane rests on an
# elastic support (Zhu 2014, section 5.1: "the phantom base plane ... moves slightly"). Its marker
# positions are committed in data/truth/truth_run/ (`cardiocal synth --stage truth_run` recomputes).
truth_run:
  shear_modulus_kpa: 36.75        # mu = E / 3, E = 110.25 kPa
  base_stiffness_kpa_per_mm: 10.0  # elastic base support (compliance mu / k = 3.7 mm)
  apex_stiffness_kpa_per_mm: 200.0  # the apex face glued to the drive disk (Zhu 2014: "attached"), not rigidly:
                                  # a slip the workflow's default model lacks; it also lets the mesh be refined
                                  # (a rigid bond inverts a rim element at 4.5 mm and finer)
  element_size_mm: 4.0            # converged: 5.0 against 4.0 mm differ by at most 1.73 % of a marker's peak displacement
                                  # (benchmarks/truth_run_convergence.py)
  time_step_s: 0.02
  markers:                        # markers 1-4 (Fig 1(c)): embedded under the surface facing the top camera
    camera: top
    depth_axis: "+x"
    depth_mm: 0.5
    surface: epi
    seen_mm:
      1: {y: 8.0, z: -15.0}
      2: {y: -8.0, z: -30.0}
      3: {y: 6.0, z: -45.0}
      4: {y: -4.0, z: -60.0}

# The long-axis slice of the tagged MRI (Zhu 2014 Fig 8): the plane y = 0 through the long axis,
# in-plane axes c1 = x and c2 = z; the truth run samples its displacement for issue 8.
tagged_slice:
  origin_mm: [0.0, 0.0, 0.0]
  axes: [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
  c1_range_mm: [-45.0, 65.0]
  c2_range_mm: [-75.0, 2.0]
  pixel_mm: 1.5                   # truth-run sampling of the wall
  image_pixel_mm: 1.4             # the scanner's pixel
  image_c2_range_mm: [-96.0, 2.0] # the image's field of view along z covers the apex at full extension
  frames: 20
  frame_interval_s: 0.05
  tags: {tag_spacing_mm: 6.0, t1_s: 0.8, tissue_intensity: 1.0, background_intensity: 0.12, noise_sd: 0.03, supersample: 3}
  sectors:                        # A: LV free wall, B: septum, near the mid-ventricle
    A: {polygon_mm: [[-25.0, -40.0], [-17.5, -40.0], [-17.5, -30.0], [-25.0, -30.0]]}
    B: {polygon_mm: [[17.5, -40.0], [25.0, -40.0], [25.0, -30.0], [17.5, -30.0]]}

# The pressure-volume recording (issue 21): a conductance catheter in the 0D ventricle of Caruel 2013
# (section 2.1) with the papillary phantom's muscle (papillary.law: the same animal) and its own
# sigma0 and circulation, written by the independent event-driven code of
# cardiocal.synth.cavity_truth, with what the workflow's 0D model lacks: a pericardial sac.
pv_loop:
  heart_rate_bpm: 75.0            # a 0.8 s beat (paper Fig 4)
  recorded_beats: 8
  first_beat_s: 0.137             # the first stimulus after the recording starts
  initial_arterial_pressure_pa: 1.0e+4
  relative_tolerance: 1.0e-6      # Radau's; the beat agrees with a 1e-8 run to 1e-5 of its volumes
  sigma0_pa: 1.3e+5               # the paper's Fig 4 has 1.1e5
  geometry: {radius_m: 0.0249, thickness_m: 5.0e-3, density_kg_m3: 1000.0}   # paper Fig 4
  valves: {aortic_resistance_pa_s_m3: 1.0e+6, mitral_resistance_pa_s_m3: 1.0e+6}
  circulation: {Cp_m3_per_pa: 2.2e-9, Rp_pa_s_m3: 1.2e+7, Cd_m3_per_pa: 2.0e-8, Rd_pa_s_m3: 7.5e+7, Pvs_pa: 1.0e+3}
  atrial_pressure:                # the atrial kick late in diastole
    time_s: [0.0, 0.52, 0.64, 0.74, 0.8]
    pressure_pa: [360.0, 360.0, 800.0, 360.0, 360.0]
  pericardium:                    # P_ext = stiffness (exp((V - free volume) / scale) - 1) above the free volume
    stiffness_pa: 120.0
    free_volume_m3: 1.25e-4
    scale_volume_m3: 1.5e-5
  catheter:
    sample_rate_hz: 1000
    parallel_conductance_m3: 8.0e-6   # at the start of the recording (subject.yaml)
    drift_m3_per_s: 1.5e-7            # the parallel conductance's drift (1 mL over the 6.4 s)
    volume_noise_sd_m3: 3.0e-7
    pressure_noise_sd_pa: 40.0
