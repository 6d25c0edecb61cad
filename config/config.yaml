# The paper's programme: Hopkins & Hibler (1991), docs/model.md sections 7-9.
# Every value the paper leaves open is marked (choice) and listed in docs/choices.md.

constants:                    # docs/model.md section 7
  mean_diameter: 0.05         # m
  pstar: 0.00625              # N, plastic limit
  ks: 2.5e+5                  # N/m, tangential spring
  rho: 1.0                    # kg/m^2 (unit thickness)

# Sample preparation (docs/model.md section 8); keys of floedem.runs.samples.Preparation.
preparation:
  n_disks: 1000               # (choice) N, docs/model.md section 2
  fill_area_fraction: 0.4     # (choice) loose random fill
  aspect_ratio: 1.0           # (choice) Ly / Lx
  fill_speed: 0.01            # (choice) m/s, rms random velocity per component
  kn: 2.5e+5                  # (choice) N/m, elastic normal stiffness, compaction only
  damping_ratio: 0.3          # (choice) normal contact damping while compacting
  drag: 20.0                  # (choice) 1/s, background drag while preparing
  compaction_rate: 1.0        # (choice) 1/s, isotropic, slowed by the pressure servo
  compaction_mu: 0            # friction while compacting: 0 is the paper's elastic normal force
                              #   alone, so the compaction depends on the seed only and every mu
                              #   relaxes from the same sample; null (the sample's own mu) or a
                              #   positive value departs from the paper
  stop_pressure: 0.0399       # (choice) densest state: target pressure in units of kn,
                              #   calibrated: results/calibration/calibration.csv
  stop_tolerance: 0.02        # (choice) relative band around the target pressure
  stop_coordination: 3.0      # (choice) connected network at the densest state
  stop_speed: 1.0e-4          # (choice) m/s, quasi-static at the densest state
  compaction_interval: 0.005  # s
  compaction_max_time: 5.0    # s, bound: no densest state by then is an error
  relax_interval: 0.005       # s
  relax_max_time: 1.0         # s, bound: not at rest by then is an error
  rest_speed: 1.0e-5          # (choice) m/s, rest criterion: every disk slower
  safety_factor: 0.2          # time-step safety factor while preparing
  margin: 0.1                 # neighbour-list skin over the mean diameter

# Threads of one kernel run (floedem.core.Phase.threads; the same bits on any count, so no file
# name or attribute of a result depends on it): jobs of cells of at least from_disks disks
# (preparation and experiments) ask Snakemake for `large` threads, the others for one, so
# that `snakemake -j2` keeps running two jobs of the programme's N = 1000 at once.
threads:                      # threads of one experiment or preparation job (Phase.threads; the
  large: 2                    #   bits do not depend on them, docs/kernel.md): cells of from_disks
  from_disks: 4000            #   disks or more take `large` threads, smaller ones one

samples:
  seeds: [1, 2, 3]            # docs/model.md section 7: three samples per friction value (and per set);
                              #   the number of samples of every product (config/ten_samples.yaml: ten)

strong:                       # `snakemake -j2 strong`: the claims of these sets at these samples,
  seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]   # results/tables/claims_10_samples.csv (the seeds shared
  sets: [friction, damping, divergence]    #   with samples.seeds reuse their samples and runs)

experiments:
  e_c: 0.02                   # 1/s, constant principal strain rate
  e_v: [0.02, 0.01, 0.005, 0.0, -0.01, -0.02]   # variable principal strain rates
  orientations: [x, y]        # e_c on x, then on y
  margin: 0.1                 # (choice) neighbour-list skin over the mean diameter
  allow_flagged: false        # experiments whose time step is past its limit (chatter_flagged,
                              #   above_stable_limit) stop every product with an error naming
                              #   them; true carries them, marked flagged (floedem.runs.flags)
  # per kv: duration and averaging interval (docs/model.md section 7), time-step safety factor
  # (choice), and the scheme (explicit unless given) with the implicit solver's setting (a
  # solver: block of floedem.core.SolverSettings, its defaults unless given; implicit rows only).
  # Every kv runs the tangentially implicit variant (docs/implicit.md, "The programme's
  # defaults": the fastest setting measured within 1% of the explicit reference on every sweep
  # run, none flagged) at a safety factor of floedem.implicit_time_step past 1 (the variant has
  # no stability limit; 4 to 40 steps per averaging interval) with a fixed number of sweeps
  timing:
    - {kv: 25, duration: 0.1, interval: 0.02, safety_factor: 30, scheme: implicit,
       solver: {tangential: implicit, max_sweeps: 20, fail_factor: .inf}}
    # kv = 100: the tangential row not over-relaxed (at mu = 1 it cycles at omega 1.4), the
    # normal row at the default 1.4 (docs/implicit.md, "The solve at kv = 100")
    - {kv: 100, duration: 0.1, interval: 0.02, safety_factor: 3, scheme: implicit,
       solver: {tangential: implicit, max_sweeps: 10, tangential_relaxation: 1.0,
                fail_factor: .inf}}
    - {kv: 2000, duration: 0.03, interval: 0.002, safety_factor: 10, scheme: implicit,
       solver: {tangential: implicit, max_sweeps: 10, fail_factor: .inf}}

sets:
  friction: {kv: [100], mu: [0.1, 0.5, 1.0]}        # Figure 2
  damping: {kv: [25, 100, 2000], mu: [0.5]}         # Figure 3
  divergence:                                       # Figure 4
    kv: 2000
    mu: 0.5
    e_v: [-0.03, -0.04, -0.05, -0.076, -0.10]
    times: [0.01, 0.02, 0.03]
    # the loosening network of these runs needs the lagged scheme's small step: the
    # tangentially implicit variant damps its collisions and misses by 4 to 7% at any step
    # tried (docs/implicit.md); the solver to its tolerance 1e-3 P*
    timing: {safety_factor: 0.3, scheme: implicit}
  size_check: {kv: 100, mu: 0.5}                    # doubled CA against the normal CA

figure1:                      # the snapshot drawn in Figure 1
  mu: 0.5
  kv: 100
  e_v: -0.02
  orientation: x
  seed: 1
  time: 0.05

calibration:                  # `snakemake -j2 calibrate` (docs/model.md section 8: the one published value)
  target: 6.9                 # P*/m^2: deviatoric principal stress, mu 0.5, kv 100, pure shear
  mu: 0.5
  kv: 100
  stop_pressure: [0.025, 0.03, 0.035, 0.04, 0.045, 0.05, 0.06]   # the scan near the target
  fit_degree: 2               # polynomial in stop_pressure through the scan; its root is chosen
  significant_digits: 3       # the chosen value: the root to this many significant digits
  tolerance: 0.02             # the confirmation at the chosen value: within 2% of the target, or
                              #   its standard error (seeds x orientations) where that is larger
  enforce: true               # fail when preparation.stop_pressure is not the chosen value and
                              #   its own run misses the tolerance, or when the confirmation
                              #   misses it (floedem.studies.calibration.calibration_problems)
  sensitivity:                # one parameter changed at a time from the defaults above
    kn: [1.0e+5, 1.0e+6]
    compaction_rate: [0.3, 3.0]
    compaction_mu: [own]      # the old choice: compaction with the sample's own friction
  overlap_limit: 0.05         # physically sensible: mean overlap below 5% of a diameter
  result: results/calibration/calibration.csv

sensitivity:                  # `snakemake -j2 sensitivity`: the pure-shear sigma1' parts against
                              # each choice left open, one change at a time from the defaults
                              # (results/tables/model_sensitivity.csv; floedem.studies.sensitivity)
  mu: 0.5
  kv: 100                     # timing: experiments.timing of this kv
  snapshots_per_interval: 4   # stress arm: contact-network snapshots per interval after the first
  inertia_factor: [0.5, 2.0]  # I = factor m r^2 / 2 (2: a ring, m r^2)
  window: [all, last, second_half]   # yield point over these intervals (default: after the first)
  stop_pressure_factor: [0.8, 1.2]   # times preparation.stop_pressure, samples prepared anew
  n_disks: [500, 2000]        # other N, the same preparation otherwise
  # readings of the model the paper leaves open, each on the whole friction set (sets.friction,
  # every rate, seed and orientation at this kv; floedem.studies.readings): no_rotation,
  # cap_previous (eq. 7 against the previous step's normal force), eq10_step (explicit at the
  # eq. 10 limit), sphere_mass (m ~ r^3, I = 2/5 m r^2), ut_no_space (U_t without the strain
  # rate of space: contradicts eq. 3 as printed)
  readings: [no_rotation, cap_previous, eq10_step, sphere_mass, ut_no_space]
  # the readings that move the mu total by more than the threshold (the table's rule fails
  # naming any missing) also run with stop_pressure recalibrated to calibration.target, each
  # from a stop_pressure scan that brackets its root (a choice of bracket, not of value)
  recalibrate:
    - {reading: no_rotation, stop_pressure: [0.008, 0.012, 0.016, 0.02, 0.025]}  # 9.17 at 0.0399
    - {reading: ut_no_space, stop_pressure: [0.035, 0.04, 0.045, 0.05, 0.055]}   # 6.68 at 0.0399
  recalibration_threshold: 2.0   # standard errors of the paired change of the mu total

claims:                       # tolerances of the "nearly constant" / "close to" claims (docs/claims.md)
  confidence: 0.95            # of every verdict: holds where the claim's one-sided p < 1 - confidence
  stress_floor: 1.0e-3        # claim 11's fall rate: over the part of a run where |sigma| stays
                              #   above this share of its first interval's
  major_stress: 0.05          # relative change of sigma_c at uniaxial convergence, kv 25 -> 2000
  coordination: 0.05          # relative change of the coordination over a sweep run
  origin: 0.05                # divergent curve end / axis crossing, distance over the isotropic point
  size: 0.05                  # relative size effect of the doubled cell
  aspect_ratio: 0.2           # |e - 2| of the fitted Hibler ellipse
  shape_aspect_ratio: 0.2     # claims 15-16: change of the fitted e between two curves ("similar")
  shape_distance: 0.02        # claims 15-16: rms difference of two curves' q(p), each over its
                              #   isotropic point: what a change of e by shape_aspect_ratio at e = 2
                              #   makes (docs/claims.md)
  network: 0.1                # claim 10: share of a sweep run's contacts lost (or made), first to
                              #   last interval end; the divergent runs' control must exceed it
  orientation_bins: 3         # claim 17: equal bins of the contact normal's angle from the minor
                              #   strain-rate axis, 0 to 90 degrees
  failing_step_error:         # claim 9: how much too low (relative) the programme's step makes the
                              #   failing fraction, the most over ratios 1 to -1, measured by the
                              #   run-time-against-error study (mu 0.5, seed 1, N 1000; low in every
                              #   case; docs/claims.md)
    - {kv: 25, error: 0.023}
    - {kv: 100, error: 0.039}     # measured at kv = 100's setting before (safety factor 5, 20
                                  #   sweeps); the present one gives 0.025 against that one's 0.032
                                  #   (kernel/tools/implicit_steps.py, the same cases), so 0.039 bounds it
    - {kv: 2000, error: 0.167}

convergence:                  # run time against error, stability: `snakemake -j2 benchmarks`
  mu: 0.5
  seed: 1
  n_disks: [1000, 2000, 4000] # the first runs the full sweep, the others the size grid
  kv: [25, 100, 2000]
  ratios: [1.0, 0.0, -1.0, -2.5]  # e_v / e_c: isotropic, uniaxial convergence, pure shear,
                              #   divergence (e_v = -0.05, a Figure 4 run; at -5 the sample loses
                              #   nearly all its stress, and errors relative to it mean little)
  timing_override: []        # per kv: the study's own duration and interval, replacing those of
                              #   experiments.timing (rows {kv, duration, interval}); none: the
                              #   experiments' timing
  safety_factors: [0.02, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.7, 1.0, 1.5, 2.0]  # smallest: reference
  bisection_steps: 4          # accuracy limit: bisections inside the first step past tolerance
  tolerance: 0.01             # the error the defaults must stay under
  margin: 0.1                 # the sweep's neighbour margin (over <d>)
  margins: [0.02, 0.3, 1.0]   # cost only, at margin_safety_factor: stresses agree to round-off
  margin_safety_factor: 0.3
  perturbations: [1.0e-12, 1.0e-6]  # chaos and sensitivity floors: positions x (1 + p)
  perturbation_safety_factor: 0.2
  size_ratios: [-1.0]         # the other N: these ratios, this grid, against their finest run
  size_safety_factors: [0.1, 0.2, 0.3, 0.4, 0.5, 1.0]
  step_check_windows: [1.0, 0.5, 0.2, 0.1]  # half-step check: candidate windows (of an
                              #   interval) measured on every run, besides the experiment's own
  implicit:                   # the implicit scheme at the sweep's N and every ratio, against the
    kv: [25, 100, 2000]       #   explicit case's reference (so each kv is one of convergence.kv)
    safety_factors: [0.2, 0.3, 0.5, 0.7, 1.0, 1.5]  # of floedem.implicit_time_step
    solvers:                  # solver: blocks (floedem.core.SolverSettings); each runs the whole
                              #   sweep, its steps' sweeps end at tolerance (units of P*) or
                              #   max_sweeps, and never fail (the study measures the error; the
                              #   final residual is recorded)
      - {tolerance: 1.0e-3, max_sweeps: 3, relaxation: 1.0}
      - {tolerance: 1.0e-3, max_sweeps: 5, relaxation: 1.0}
      - {tolerance: 1.0e-3, max_sweeps: 200, relaxation: 1.4}
      # the tangentially implicit variant at the programme's settings (experiments.timing),
      #   past the lagged scheme's stability limit: a {solver, safety_factors} entry
      #   twins: every run again from positions x (1 + 1e-12, the smallest of perturbations),
      #   its own chaos floor (flag_quality.csv's missed_within_chaos; twice the entry's cost)
      - {solver: {tangential: implicit, max_sweeps: 10}, safety_factors: [1, 2, 3, 5, 10, 20, 30, 50],
         twins: true}
      - {solver: {tangential: implicit, max_sweeps: 20}, safety_factors: [1, 2, 3, 5, 10, 20, 30, 50],
         twins: true}
  blowup:                     # elastic phase with kn = ks, cn = kv (the oscillator of eq. 10)
    scan: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.8, 1.0, 1.5, 2.0]
    bisection_steps: 6
    steps: 2000               # trial length in steps of the oscillator limit (same time for all)
    energy_factor: 100.0      # blow-up: kinetic energy above this times the reference run's
    reference_safety_factor: 0.1
    vp_safety_factors: [2.0, 5.0, 10.0]   # viscous-plastic far past its limit: must complete
    large_n: 20000            # short runs of a large jittered lattice at the configured factors
    large_n_steps: 1000

size_convergence:             # the yield points against N: `snakemake -j2 size`, not part of `all`
                              #   (floedem.studies.size); every sample prepared as the programme's
  mu: 0.5
  kv: 100                     # timed by its row of experiments.timing
  n_disks: [1000, 2000, 4000, 8000, 16000]
  seeds: [1, 2, 3]
  ratios: [1.0, 0.0, -1.0]    # e_v / e_c: isotropic, uniaxial convergence, pure shear
  tolerance: 0.01             # the sample spread (over the mean stress) the study looks for
  confidence: 0.95            # does the mean move with N: the common-mean test at this level

limit:                        # the infinite-viscosity limit: `snakemake -j2 limit`, not part of `all`
                              #   (floedem.studies.limit, docs/implicit.md); the ratios are
                              #   experiments.e_v / e_c, the samples the programme's relaxed ones
  mu: 0.5
  kv: [250, 500, 1000, 2000, 1.0e+4, 1.0e+5, 1.0e+6]   # implicit scheme, every kv at one step
  reference_kv: 2000          # claim 8's curve; also run on to long_duration
  orientation: x
  seeds: [1, 2, 3]
  duration: 0.03              # s, the kv = 2000 timing (experiments.timing)
  interval: 0.002             # s
  long_duration: 0.1          # s: a steady state at the duration?
  implicit:                   # the implicit runs (docs/implicit.md)
    safety_factor: 0.5        # of floedem.implicit_time_step
    solver:                   # floedem.core.SolverSettings
      tolerance: 1.0e-4       # P*: the kv steps of the limit are ~0.1%, 1e-3 moves sigma_v 0.5%
      max_sweeps: 1000
      relaxation: 1.5
      fail_factor: 100
  explicit:                   # checks of the implicit runs where both schemes exist (all ratios
    safety_factor: 0.3        #   unless given); safety factor of eq. (10)
    runs:
      - {kv: 2000, seeds: [1, 2, 3]}
      - {kv: 1.0e+4, seeds: [1]}
      - {kv: 1.0e+5, seeds: [1], ratios: [-1.0]}   # about 100 s of kernel time
  noise_floor: 0.002          # relative to the mean stress: a smaller change of the sweep is noise
  tolerance: 0.05             # claim 8: relative distance of the kv = 2000 curve from the limit
  benchmark: {n: 1000, duration: 0.03, interval: 0.002}   # results/benchmarks/implicit.json
