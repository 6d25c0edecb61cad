# A small programme for a first look and for CI: every final product in a few minutes.
# Merged over config.yaml by `--configfile config/quick.yaml`; sets every key it changes.
preparation:
  n_disks: 200
samples:
  seeds: [1]
strong:
  seeds: [1, 2, 3]
  sets: [friction, damping, divergence]

experiments:
  e_c: 0.02
  e_v: [0.02, 0.0, -0.02]
  orientations: [x, y]
  margin: 0.1
  allow_flagged: false
  timing:
    # the full programme's schemes (config/config.yaml) but at kv = 100
    - {kv: 25, duration: 0.04, interval: 0.01, safety_factor: 30, scheme: implicit,
       solver: {tangential: implicit, max_sweeps: 20, fail_factor: .inf}}
    # kv = 100 explicit, as before: at N = 200 the variant's half-step check flags mu = 1 pure
    # shear at every safety factor tried (10, 5, 2, 1), the chaos of so small a sample
    - {kv: 100, duration: 0.04, interval: 0.01, safety_factor: 0.2}
    - {kv: 2000, duration: 0.006, interval: 0.002, safety_factor: 3, scheme: implicit,
       solver: {tangential: implicit, max_sweeps: 10, fail_factor: .inf}}   # 10 flags N = 200
sets:
  friction: {kv: [100], mu: [0.1, 0.5, 1.0]}
  damping: {kv: [25, 100, 2000], mu: [0.5]}
  divergence:
    kv: 2000
    mu: 0.5
    e_v: [-0.04, -0.10]
    times: [0.002, 0.004, 0.006]
  size_check: {kv: 100, mu: 0.5}
figure1:
  mu: 0.5
  kv: 100
  e_v: -0.02
  orientation: x
  seed: 1
  time: 0.02
calibration:                  # N = 200 and one seed cannot calibrate the full programme: the
  target: 6.9                 #   machinery runs and reports, the check is not enforced
  mu: 0.5
  kv: 100
  stop_pressure: [0.02, 0.04, 0.06]
  fit_degree: 1
  significant_digits: 3
  tolerance: 0.02
  enforce: false
  sensitivity:                # merged into config.yaml's (an overlay replaces lists, not the
    kn: [1.0e+6]              #   mapping): one value of each parameter there
    compaction_rate: [3.0]
    compaction_mu: [own]
  overlap_limit: 0.05
  result: results/calibration/calibration.csv
sensitivity:
  mu: 0.5
  kv: 100
  snapshots_per_interval: 2
  inertia_factor: [2.0]
  window: [last]
  stop_pressure_factor: [1.2]
  n_disks: [400]
  readings: [no_rotation]
  recalibrate: []
  recalibration_threshold: 2.0
claims:
  confidence: 0.95
  stress_floor: 1.0e-3
  major_stress: 0.05
  coordination: 0.05
  origin: 0.05
  size: 0.05
  aspect_ratio: 0.2
  shape_aspect_ratio: 0.2
  shape_distance: 0.02
  network: 0.1
  orientation_bins: 3
  failing_step_error:         # measured at the full programme's steps (config/config.yaml): the
    - {kv: 25, error: 0.023}  #   quick programme's own steps are not measured
    - {kv: 100, error: 0.039}
    - {kv: 2000, error: 0.167}
convergence:
  mu: 0.5
  seed: 1
  n_disks: [200, 400]
  kv: [25, 100, 2000]
  ratios: [-1.0, -2.5]
  timing_override:            # shorter runs than the experiments' (experiments.timing)
    - {kv: 25, duration: 0.01, interval: 0.005}
    - {kv: 100, duration: 0.01, interval: 0.005}
    - {kv: 2000, duration: 0.002, interval: 0.001}
  safety_factors: [0.1, 0.5, 2.0]
  bisection_steps: 1
  tolerance: 0.01
  margin: 0.1
  margins: [0.3]
  margin_safety_factor: 0.5
  perturbations: [1.0e-12, 1.0e-6]
  perturbation_safety_factor: 0.5
  size_ratios: [-1.0]
  size_safety_factors: [0.2, 0.5]
  step_check_windows: [1.0, 0.2]
  implicit:
    kv: [2000]
    safety_factors: [0.5, 1.5]
    solvers:
      - {tolerance: 1.0e-3, max_sweeps: 5, relaxation: 1.0}
  blowup:
    scan: [0.2, 0.5, 1.0, 2.0]
    bisection_steps: 2
    steps: 200
    energy_factor: 100.0
    reference_safety_factor: 0.2
    vp_safety_factors: [5.0]
    large_n: 2000
    large_n_steps: 100
size_convergence:             # `snakemake -j2 size --configfile config/quick.yaml`: a first look
  mu: 0.5
  kv: 100
  n_disks: [100, 200]
  seeds: [1, 2]
  ratios: [1.0, 0.0, -1.0]
  tolerance: 0.01
  confidence: 0.95

limit:
  mu: 0.5
  kv: [2000, 1.0e+4, 1.0e+5]
  reference_kv: 2000
  orientation: x
  seeds: [1]
  duration: 0.006
  interval: 0.002
  long_duration: 0.012
  implicit:
    safety_factor: 0.5
    solver: {tolerance: 1.0e-4, max_sweeps: 1000, relaxation: 1.5, fail_factor: 100}
  explicit:
    safety_factor: 0.3
    runs:
      - {kv: 2000, seeds: [1]}
  noise_floor: 0.002
  tolerance: 0.05
  benchmark: {n: 200, duration: 0.006, interval: 0.002, reference_safety_factor: 0.1}
