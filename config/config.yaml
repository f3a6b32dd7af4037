# cardiocal configuration. Every parameter of the workflow lives here; workflow/schemas/config.schema.yaml
# validates it and documents each key. Units are in the key names.

# Measured data (the shipped folder is a digital phantom written by `cardiocal synth`;
# point this at a real experiment's folder of the same format, see data/raw/README.md).
data_dir: data/raw
results_dir: results

# Phantom cases: raw files relative to data_dir. Adding a case is adding an entry here.
cases:
  A:
    markers: markers/case_A.csv
    tagged: tagged/case_A.h5           # optional: long-axis tagged MRI series
    drive_pressure_kpa: 137.9
  B:
    markers: markers/case_B.csv
    tagged: tagged/case_B.h5
    drive_pressure_kpa: 275.8

# Apex-plane motion from the camera marker tracks (Zhu 2014, section 3, eq. 1, Figs 3-4).
motion:
  cameras: markers/cameras.yaml
  apex_marker: 5
  w_cameras: [side]             # cameras whose image shows the long axis (w of marker 5)
  cycle_period_s: 1.0
  grid_step_s: 0.001            # uniform output time grid
  spline:
    smoothing: gcv              # generalized cross-validation (scipy make_smoothing_spline)
    robust_iterations: 6        # iteratively reweighted fits (Tukey bisquare) against outliers
    tukey_c: 4.685              # bisquare tuning constant, in robust standard deviations
    outlier_threshold_sd: 4.0   # points beyond this many robust SDs are flagged as outliers

# Papillary-muscle twitch recordings (Caruel 2013, Fig 2; format in data/raw/README.md).
papillary:
  twitches: papillary/twitches.csv
  specimen: papillary/specimen.yaml

# 1D fibre model and its calibration on the twitches (Caruel 2013, sections 1, 2.2, 3; Fig 3).
fiber:
  elements: 1                   # linear elements along the fibre (the twitch is converged at N = 1, see tests)
  density_kg_m3: 1000.0
  time_step_s: 0.001            # implicit BDF2 step (events are located inside a step)
  law:                          # initial values of the calibration (paper Fig 3 where it gives them)
    passive: {C0_pa: 9.0e+4, C1: 4.0e-3, C2_pa: 9.0e+4, C3: 4.0e-3, eta_pa_s: 100.0}
    series: {Es_pa: 5.0e+6, mu_pa_s: 100.0}
    crossbridge:
      k0_pa: 5.0e+4
      sigma0_pa: 1.34e+4
      n0: {strain: [0.0, 0.2, 0.4], value: [0.0, 0.5, 1.0]}   # Frank-Starling fraction, piecewise linear
    relaxation:
      alpha_r_s: 0.12
      m0: {strain: [0.15, 0.4], value: [1.5, 1.0]}             # target of w; m0 = 1 at the top knot (only k_rs m0 is identifiable)
    activation: {k_atp_per_s: 20.0, k_rs_per_s: 15.0, onset_s: 0.01, duration_s: 0.15, ramp_s: 0.002}
  calibration:
    activation: [activation.k_atp_per_s, activation.k_rs_per_s, activation.onset_s, activation.duration_s]
    relaxation: [relaxation.alpha_r_s, "relaxation.m0[0]"]
    joint: [passive.C0_pa, passive.C2_pa, crossbridge.k0_pa, crossbridge.sigma0_pa, "crossbridge.n0[0]", "crossbridge.n0[1]",
            activation.k_atp_per_s, activation.k_rs_per_s, activation.onset_s, activation.duration_s,
            relaxation.alpha_r_s, "relaxation.m0[0]"]
    probe: [passive.C1, passive.C3, passive.eta_pa_s, series.Es_pa, series.mu_pa_s]   # fixed; identifiability reported
    bounds:
      passive.C0_pa: [1.0e+3, 1.0e+7]
      passive.C2_pa: [1.0e+3, 1.0e+7]
      crossbridge.k0_pa: [1.0e+3, 1.0e+6]
      crossbridge.sigma0_pa: [1.0e+3, 1.0e+6]
      crossbridge.n0[0]: [0.0, 1.0]
      crossbridge.n0[1]: [0.01, 1.0]
      activation.k_atp_per_s: [1.0, 200.0]
      activation.k_rs_per_s: [1.0, 200.0]
      activation.onset_s: [0.0, 0.05]
      activation.duration_s: [0.02, 0.4]
      relaxation.alpha_r_s: [0.005, 2.0]
      relaxation.m0[0]: [0.05, 20.0]
    max_iterations: 30
    max_relative_se: 0.5
    max_abs_correlation: 0.99
    free_if_warranted: true         # test each held-fixed (probe) parameter from the data and free it if warranted; false: report only
    freeing_significance: 0.01      # family-wise level of the score tests (Bonferroni over the parameters still fixed)
    min_predicted_reduction: 0.25   # linearised share of the excess misfit a parameter must promise to be refitted
    min_excess_reduction: 0.5       # share of the excess misfit the joint refit with it free must remove
    min_preload_consistency: 0.8    # share of a per-preload fit's reduction one value must achieve (one value at every preload)
    free_bounds_factor: 10.0        # bounds [v/f, v f] of a freed parameter without a bounds entry

# What the calibrated 1D fibre gets wrong, the cause among nested extensions, and the gain.
discrepancy_fiber:
  significance: 0.01            # of the likelihood-ratio test, Bonferroni-corrected over the candidates fitted
  fit_top: 4                    # candidates fitted (the best by score test; 4 = every candidate: the score test misranks strongly nonlinear ones)
  bootstrap_samples: 2000       # resamples of whole held-out residual series for the gain's 95 % interval
  seed: 9
  max_nfev: 40                  # least-squares iterations a fit
  tolerance: 1.0e-6             # ftol = xtol = gtol of the least-squares fits
  min_gain_percent: 1.0         # a cause must cut the held-out RMSE by at least this much (practical significance)
  candidates: [preload_dependent_relaxation, series_elastic_nonlinearity, transducer_lag, length_dependent_activation]
  noise_tolerance: 0.1          # held-out misfit within the noise up to (1 + this) noise SDs RMS (the verdicts none / named)
  misfit_alpha: 0.05            # level of the held-out misfit test (whole residual series resampled)
  min_explained_fraction: 0.5   # share of the baseline's excess misfit a candidate must explain to be named (else: unexplained)
  discovery: {penalties: 40, bootstrap_samples: 200}   # sparse correction of an unexplained / partial misfit (lasso path, series bootstrap)
  x_scale: jac                  # trust-region scaling of the fits: jac (Jacobian column norms) or typical
  extra_starts: 0               # more starts of each extension's fit (k/(n+1) of the way to its bound); 0: the fits converge from the one-step start
  difference_step: 1.0e-6       # relative forward-difference step of the Jacobians (1e-3 straddled the minimum along activation.duration_s)
  parameter_error: refit        # fitted parameters' error out of the held-out sums: refit (exact: chi2 all - chi2 training) or linearised
  folds: 2                      # interleaved afterload groups at every preload (held-out prediction)
  heldout_folds: [afterload, preload]   # fold families pooled for held-out prediction: interleaved afterload groups, the other preload
  time_step_s: 0.001            # implicit BDF2 step of the fibre simulations
  elements: 1
  density_kg_m3: 1000.0
  reference_strain: 0.4         # e_ref of the preload- and length-dependent candidates
  reclamp_guard_s: 0.003        # force samples this close to the model's re-clamp carry no weight (the lever's impact, see docs)
  base_parameters:              # calibrated parameters refitted with every candidate: [lower, upper]
    passive.C0_pa: [1.0e+3, 1.0e+7]   # all the joint parameters of the calibration: a Jacobian is one batched
    passive.C2_pa: [1.0e+3, 1.0e+7]   # simulation whatever their number, and parameters left at values that
    crossbridge.k0_pa: [1.0e+3, 1.0e+6]   # absorbed the effect would bias the extension's parameter
    crossbridge.sigma0_pa: [1.0e+3, 1.0e+6]
    crossbridge.n0[0]: [0.0, 1.0]
    crossbridge.n0[1]: [0.01, 1.0]
    activation.k_atp_per_s: [1.0, 200.0]
    activation.k_rs_per_s: [1.0, 200.0]
    activation.onset_s: [0.0, 0.05]
    activation.duration_s: [0.02, 0.4]
    relaxation.alpha_r_s: [0.005, 2.0]
    relaxation.m0[0]: [0.05, 20.0]
    series.mu_pa_s: [1.0, 1.0e+4]     # and the two viscosities the calibration holds fixed: a series viscosity
    passive.eta_pa_s: [1.0, 1.0e+4]   # low-passes the force like a transducer lag, a passive one slows shortening
  candidate_bounds:             # [lower, upper] of each candidate's parameter (must contain 0, the baseline)
    preload_dependent_relaxation: [-0.5, 0.5]       # delay_s_per_strain (s per unit preload strain)
    series_elastic_nonlinearity: [-60.0, 400.0]     # stiffening (1)
    transducer_lag: [0.0, 0.03]                     # lag_s (s)
    length_dependent_activation: [-6.0, 6.0]        # sensitivity (1)

# 0D ventricle: sphere with the muscle law, valves, two-stage Windkessel (Caruel 2013 section 2.1, Fig 4).
# Set `paper` uses fiber.law (the Fig 3 parameters where the paper gives them), set `calibrated` the
# law of results/fiber/calibration.json; both take sigma0, the geometry and the circulation below.
cavity0d:
  sets: [paper, calibrated]
  period_s: 0.8
  time_step_s: 0.002              # BDF2 step
  max_cycles: 40                  # beats allowed to reach the periodic steady state
  steady_tolerance: 1.0e-4        # relative change of V, Par, Pd over one beat
  initial_arterial_pressure_pa: 1.0e+4
  sigma0_pa: 1.1e+5               # paper Fig 4
  geometry: {radius_m: 0.0249, thickness_m: 5.0e-3, density_kg_m3: 1000.0}   # paper Fig 4
  valves: {aortic_resistance_pa_s_m3: 1.0e+6, mitral_resistance_pa_s_m3: 1.0e+6}
  circulation: {Cp_m3_per_pa: 2.5e-9, Rp_pa_s_m3: 1.0e+7, Cd_m3_per_pa: 1.8e-8, Rd_pa_s_m3: 8.25e+7, Pvs_pa: 1.0e+3}   # paper Fig 4
  atrial_pressure:                # periodic: ends at the period with its first value
    time_s: [0.0, 0.5, 0.62, 0.72, 0.8]
    pressure_pa: [300.0, 300.0, 700.0, 300.0, 300.0]
  pericardial_restraint:          # P_ext = stiffness ((V - free volume) / free volume)^2 above the free volume
    stiffness_pa: 0.0             # 0: the paper's model (no pericardium)
    free_volume_m3: 1.2e-4
  calibration:                    # on the measured pressure-volume loop (pv below; cardiocal.calibrate.cavity)
    free:                         # names of cardiocal.calibrate.cavity.PARAMETERS
      - sigma0_pa
      - passive_scale             # factor on the fibre law's C0_pa and C2_pa
      - circulation.Rp_pa_s_m3
      - circulation.Cp_m3_per_pa
      - circulation.Rd_pa_s_m3
      - circulation.Cd_m3_per_pa
      - atrial_pressure_scale     # factor on atrial_pressure.pressure_pa
      - volume_drift_m3_per_s     # the catheter's parallel conductance drifts
    bounds:                       # [lower, upper]
      sigma0_pa: [1.0e+4, 1.0e+6]
      passive_scale: [0.1, 10.0]
      circulation.Rp_pa_s_m3: [1.0e+6, 1.0e+8]
      circulation.Cp_m3_per_pa: [1.0e-10, 2.0e-8]
      circulation.Rd_pa_s_m3: [1.0e+7, 1.0e+9]
      circulation.Cd_m3_per_pa: [1.0e-9, 2.0e-7]
      atrial_pressure_scale: [0.2, 5.0]
      volume_drift_m3_per_s: [-1.0e-5, 1.0e-5]
      parallel_conductance_m3: [0.0, 1.0e-4]
    max_iterations: 100           # function evaluations of the optimiser (each Jacobian one more batch)
    max_relative_se: 0.5          # identifiability flags, as in fiber.calibration
    max_abs_correlation: 0.99

# What the calibrated 0D model gets wrong about the PV recording, why, and the gain of the extension
# (cardiocal.discrepancy.cavity0d; the selection keys as in discrepancy_fiber).
discrepancy_cavity0d:
  significance: 0.01
  fit_top: 3                    # every candidate
  bootstrap_samples: 2000
  seed: 9
  max_nfev: 50                  # a regurgitant conductance's fit stopped at 30 on a development case
  tolerance: 1.0e-6
  min_gain_percent: 1.0
  candidates: [pericardial_restraint, mitral_regurgitation, viscous_wall]
  noise_tolerance: 0.1
  misfit_alpha: 0.05
  min_explained_fraction: 0.5
  discovery: {penalties: 40, bootstrap_samples: 200}   # sparse correction of an unexplained / partial misfit
  x_scale: jac
  extra_starts: 0
  start_backtracking: 8         # halve an extension's one-step start towards 0 while it fits worse than the baseline
  difference_step: 1.0e-4       # relative; far above the periodic tolerance's step between runs
  parameter_error: refit
  folds: 2                      # interleaved beats (one steady recording: fresh noise, not a new preload)
  witness_windows: 8            # windows of the cycle: the independent witnesses of model error
  steady_tolerance: 1.0e-6      # periodic steady state of every run, accelerated (the forward run's 1e-4 steps between runs)
  max_cycles: 150
  base_parameters:              # refitted with every candidate (names of cavity0d.calibration; its bounds)
    - sigma0_pa
    - passive_scale
    - circulation.Rp_pa_s_m3
    - circulation.Cp_m3_per_pa
    - circulation.Rd_pa_s_m3
    - circulation.Cd_m3_per_pa
    - atrial_pressure_scale
    - volume_drift_m3_per_s
  free_volume_shift_bounds: [-0.4, 0.4]   # the restraint's free volume, as a shift of cavity0d.pericardial_restraint.free_volume_m3
  candidate_bounds:             # [lower, upper] of each candidate's parameter (must contain 0)
    pericardial_restraint: [0.0, 5.0e+4]     # stiffness_pa (Pa)
    mitral_regurgitation: [0.0, 1.0e-8]      # regurgitant_conductance_m3_per_pa_s (m3/(Pa s))
    viscous_wall: [0.0, 5.0e+3]              # added_viscosity_pa_s (Pa s; 50 times the fibre law's)

# Conductance-catheter pressure-volume recording (raw files relative to data_dir; data/raw/README.md).
pv:
  loop: pv/loop.csv
  subject: pv/subject.yaml

# Short-axis MRI stack of the phantom (raw file relative to data_dir; see data/raw/README.md).
mri:
  stack: mri/short_axis.nii.gz

# Segment the stack and mesh it into tagged 10-node tetrahedra (Zhu 2014 section 2), or import a mesh.
mesh:
  source: segmentation          # segmentation | file (import mesh.import.path through meshio instead)
  preset: default               # a key of mesh.presets
  segmentation:
    gaussian_sigma_mm: [0.7, 0.7, 0.0]   # recursive Gaussian per axis x, y, z (paper: 1.4; see cardiocal.imaging.segment)
    bias_correction: true       # N4 bias-field correction before the threshold
    bias_shrink_factor: 2       # N4 fitted on an in-plane shrunk copy
    bias_iterations: [30, 30, 20]
    threshold: half_maximum     # half_maximum | otsu | a number in image units
    opening_radius_px: 1        # in-plane opening removing 1-pixel spurs (0: none)
    isolated_max_fraction: 0.05 # smaller bodies are removed as isolated objects; a larger one is an error
    expected_cavities: 2        # cavity openings in the body's top slice (LV and RV)
  surface:
    surface_sigma_mm: 0.0       # extra Gaussian on the grey-level function before marching cubes
    feature_angle_deg: 60.0     # surface edges sharper than this split patches (the base and apex rims)
    max_volume_change: 0.005    # re-meshed volume vs extracted surface: larger = too coarse, error
    min_jacobian_ratio: 0.2     # a curved element whose smallest det(dx/dxi) is at most this fraction of
                                # its straight element's gets straight edges (it would fold under load)
  presets:
    default: {element_size_mm: 5.5, surface_grid_mm: 1.5}   # 6,400 tetrahedra (at 6 mm an element at the rigid apex rim inverts: case A stops at t = 0.34 s)
    paper: {element_size_mm: 1.95, surface_grid_mm: 1.0}    # near the paper's mesh-B (85,515 tetrahedra)
  import:
    path: null                  # user mesh (any format meshio reads), relative to data_dir
    tags: {base: base, apex: apex, lv_endo: lv_endo, rv_endo: rv_endo, epi: epi}   # our tag -> set name in the file

# Memory (MB) and run-time limit (min) declared to the scheduler (a Slurm profile turns them into
# the job's limits) by the rules whose needs grow with the mesh. Not model parameters, so kept out
# of phantom_fe (whose change reruns the simulation); config/presets/paper.yaml has the paper
# preset's.
rule_resources:
  build_mesh: {mem_mb: 600, runtime_min: 5}
  simulate_phantom: {mem_mb: 1400, runtime_min: 10}   # default preset: peak 0.7 GB, 1.5-3 min
  compare_markers: {mem_mb: 500, runtime_min: 5}
  plot_phantom: {mem_mb: 600, runtime_min: 5}

# Phantom simulation (Zhu 2014, sections 4.2.3-5.3): the mesh driven at the apex plane by the
# fitted motion (eq. 1), the paper's model: base fixed, neo-Hookean.
phantom_fe:
  shear_modulus_kpa: 36.75          # mu = E / 3 with E = 110.25 kPa from the paper's tensile tests
  time_step_s: 0.02                 # 50 quasi-static steps over the 1 s cycle
  base_stiffness_kpa_per_mm: null   # null: base plane fixed (the paper's model); a number: elastic support
  apex_attachment_stiffness_kpa_per_mm: null  # null: apex plane rigidly bonded to the disk, eq. 1 on every
                                    # node (the paper's model); a number k: compliant bond, traction k (g - u)
  markers:                          # markers 1-4 on the surface (Fig 1(c)), tracked by one camera
    ids: [1, 2, 3, 4]
    camera: top
    depth_axis: "+x"                # the camera looks from +x: markers lie on the +x side
    depth_mm: 0.5                   # beads embedded under the surface
    surface: epi
  cavities: {lv: lv_endo, rv: rv_endo}
  paths:                            # transmural paths 1-3 (Fig 12): from the long axis at height z along direction
    "1": {z_mm: -20.0, direction: [-1.0, 0.0, 0.0]}
    "2": {z_mm: -35.0, direction: [-1.0, 0.0, 0.0]}
    "3": {z_mm: -50.0, direction: [-1.0, 0.0, 0.0]}
  path_points: 21
  solver:
    relative_tolerance: 1.0e-8      # the paper's tolerances (section 4.2.4)
    absolute_tolerance: 1.0e-10
    linear_solver: pardiso          # pardiso | scipy
    extrapolation_order: 2          # a step's initial guess: the last 3 states' quadratic in time (1: linear, 0: last state)
    reuse_factorisation: true       # GMRES on the current tangent preconditioned by an earlier factorisation
    reuse_from_dofs: 30000          # (inexact Newton-Krylov) from this many unknowns; below, or false: a
    krylov:                         # factorisation every Newton iteration (the default mesh's 37 k: 55 s a cycle reused, docs/phantom.md)
      relative_tolerance: 1.0e-8    # GMRES: |b - A x| <= tol |b|
      increment_relative_tolerance: 1.0e-4   # a step's first Newton iteration (the Dirichlet increment; its Newton error is larger)
      max_iterations: 60            # more: refactorise and solve directly
      refresh_after_iterations: 12  # a solve that needed more refactorises at the next iteration

# What the phantom simulation gets wrong, why, and the gain of the extension.
discrepancy_phantom:
  sweep: config/sweeps/phantom.tsv   # Paramspace of the sweep figure on request (snakemake results/discrepancy/sweep_phantom.png)
  time_step_s: 0.05                  # quasi-static steps of the FE runs of the candidates (and of the sweep)
  fe_runs: {tolerance_se: 1.0, max_runs: 4}   # Gauss-Newton on the FE: a new run where an FE candidate's estimate is
                                     # more than tolerance_se of its standard errors from every run; at most max_runs a candidate
  significance: 0.01                 # family-wise level of the likelihood-ratio tests (Bonferroni)
  fit_top: 3                         # candidates fitted after the score test
  bootstrap_samples: 2000
  seed: 20140317
  min_gain_percent: 2.0              # smallest held-out gain for a cause to be named
  candidates: [base_compliance, material_stiffening, marker_time_offset, camera_scale]
  noise_tolerance: 0.1               # held-out misfit within the noise up to (1 + this) noise SDs RMS (the verdicts none / named)
  misfit_alpha: 0.05                 # level of the held-out misfit test (whole residual series resampled)
  min_explained_fraction: 0.5        # share of the baseline's excess misfit a candidate must explain to be named (else: unexplained)
  parameter_error: refit             # fitted parameters' error out of the held-out sums: refit (exact: chi2 all - chi2 training) or linearised
  discovery: {penalties: 40, bootstrap_samples: 200}   # sparse correction of an unexplained / partial misfit (lasso path, series bootstrap)
  strain_witness:                    # tagged-MRI sector strains (rule bsdir_strain) fitted beside the markers, e.g. [Ezz, Erz]
    components: []                   # with strain.registration_error.estimate. Off: on the shipped data they carry ~4 % of
    last_frame_s: 0.95               # the fit's information (docs/discrepancy.md). Frames after last_frame_s are left out.
  mesh_error:                        # the stage mesh's own error in each series, as a shape of unknown amplitude (off:
    refine: false                    # true solves the baseline on a finer mesh of the segmentation, results/mesh/refined/phantom.h5;
    refinement: 1.5                  # its element size is the preset's / refinement). With geometry_error it makes the strain
    order: 2.0                       # witness's intervals cover (docs/discrepancy.md); Richardson's order p (error ~ h^p)
  geometry_error:                    # the segmented geometry's own error, as a shape of unknown amplitude:
    radial_scale: 0.0                # the stage mesh scaled about the long axis (x = y = 0) by 1 + this (0: none; 0.05 is half
                                     # a 1.3 mm voxel at the 12 mm apex face). It looks like camera_scale to the markers: on,
                                     # the stage no longer detects a camera scale error, and on the shipped phantom it takes
                                     # up base_compliance's signal too (verdict none; docs/discrepancy.md)

# Strains from the tagged MRI by B-spline deformable image registration (Zhu 2014, section 5.2).
strain:
  sectors: tagged/sectors.yaml
  bsdir:
    grid_spacing_mm: 12.0             # B-spline control-point spacing (the regularisation)
    metric: mean_squares              # mean_squares (with fading last_frame, the references fade like the frames)
                                      # | mattes (with fading none: tags fade against a constant water signal)
                                      # | correlation (widens the wall under fading; cardiocal.imaging.registration)
    histogram_bins: 32                # Mattes mutual information
    interpolator: bspline             # linear | bspline (linear biases sub-pixel registration)
    optimizer: gradient_descent       # gradient_descent (line search, physical-shift scales) | lbfgsb (lost
                                      # a 5 degree rotation under Mattes at full resolution)
    iterations: 200                   # optimizer iterations per level (at most)
    convergence_minimum: 1.0e-4       # gradient descent: stop when the metric's slope over 10 iterations is below this
    gradient_tolerance: 1.0e-6        # lbfgsb: projected-gradient tolerance
    threads: 1                        # the metric's threads: 1 for reproducible sums (late frames are round-off sensitive)
    shrink_factors: [2, 1]
    smoothing_sigmas_mm: [2.0, 0.0]
    grid_shifts: [0.0, 0.333, 0.667]  # control-grid placements (fractions of its spacing along both axes) whose
                                      # displacements are averaged: 3x the time, largest sector Err error 0.016 against 0.019
    fading: last_frame                # last_frame: frame k's reference is frame 0 faded like frame k, from the series'
                                      # last frame (back at the reference shape) | none: frame 0 for every frame
  registration_error:                 # the registration's own error in the sector strains, estimated on the FE
    estimate: false                   # model's motion imaged like the series (cardiocal.imaging.registration_error)
    tag_spacing_mm: 6.0               # the protocol's SPAMM tag spacing
    t1_s: 0.8                         # the gel's T1 (tag fading); intensities and noise are measured on the series
    supersample: 3                    # sub-pixel samples a pixel axis of the rendering (partial volume)
    draws: 4                          # noise draws: their second moment is the error's covariance (one registration each)
    seed: 20141215                    # noise of the rendered series
