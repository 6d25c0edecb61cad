$schema: "https://json-schema.org/draft/2020-12/schema"
description: floedem programme (config/config.yaml); every key is required.
type: object
additionalProperties: false
definitions:
  positive: {type: number, exclusiveMinimum: 0}
  rate: {type: number}
  # a sample's seed, at most floedem.workflow.programme.MAX_SEED
  seed: {type: integer, minimum: 0, maximum: 2147483647}
  # the implicit scheme's solve, spelled as floedem.core.SolverSettings (defaults: its own)
  solver:
    type: object
    additionalProperties: false
    properties:
      tolerance: {$ref: "#/definitions/positive"}
      max_sweeps: {type: integer, minimum: 1}
      relaxation: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 2}
      fail_factor: {type: number, minimum: 1}   # .inf: never fail
      tangential: {enum: [lagged, implicit]}   # optional: lagged unless given
      tangential_relaxation: {type: number, minimum: 0, exclusiveMaximum: 2}   # 0: relaxation's
      tangential_theta: {type: number, minimum: 0.5, maximum: 1}   # 1: backward Euler
  # one kv's timing: duration, averaging interval, safety factor, and the scheme and the
  # implicit solver's setting (the solver on implicit rows only: check_programme)
  timing_row:
    type: object
    additionalProperties: false
    required: [kv, duration, interval, safety_factor]
    properties:
      kv: {$ref: "#/definitions/positive"}
      duration: {$ref: "#/definitions/positive"}
      interval: {$ref: "#/definitions/positive"}
      safety_factor: {$ref: "#/definitions/positive"}
      scheme: {enum: [explicit, implicit]}
      solver: {$ref: "#/definitions/solver"}
  # a set's own step and scheme over its kv's timing row (floedem.workflow.programme.over_row)
  timing_overlay:
    type: object
    additionalProperties: false
    minProperties: 1
    properties:
      safety_factor: {$ref: "#/definitions/positive"}
      scheme: {enum: [explicit, implicit]}
      solver: {$ref: "#/definitions/solver"}
  # a user's set (floedem.workflow.campaigns.CampaignSet; defaults: the config's)
  campaign_set:
    type: object
    additionalProperties: false
    required: [name, mu, kv]
    properties:
      name: {type: string, pattern: "^[A-Za-z0-9][A-Za-z0-9_-]*$"}
      role: {enum: [friction, damping, divergence, size_check]}
      mu:                     # one value, or several: the set's curves
        oneOf: [{type: number, minimum: 0},
                {type: array, minItems: 1, items: {type: number, minimum: 0}}]
      kv:
        oneOf: [{type: number, exclusiveMinimum: 0},
                {type: array, minItems: 1, items: {type: number, exclusiveMinimum: 0}}]
      n_disks: {type: integer, minimum: 2}
      doubled: {type: boolean}
      sizes:
        type: object
        additionalProperties: false
        required: [distribution]
        properties:
          distribution: {enum: [eq9, power_law, lognormal]}
          ratio: {type: number, exclusiveMinimum: 1, maximum: 10}
          alpha: {type: number}
          sigma: {$ref: "#/definitions/positive"}
      stop_pressure: {$ref: "#/definitions/positive"}
      ratios: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/definitions/rate"}}
      times: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/definitions/positive"}}
      timing: {$ref: "#/definitions/timing_overlay"}  # the set's own, over its kvs' rows
      orientations:
        type: array
        minItems: 1
        uniqueItems: true
        items: {enum: [x, y]}
      seeds: {type: array, minItems: 1, items: {$ref: "#/definitions/seed"}, uniqueItems: true}
required: [constants, preparation, threads, samples, strong, experiments, sets, figure1, calibration,
           sensitivity, claims, convergence, size_convergence, limit]
properties:
  constants:
    type: object
    additionalProperties: false
    required: [mean_diameter, pstar, ks, rho]
    properties:
      mean_diameter: {$ref: "#/definitions/positive"}
      pstar: {$ref: "#/definitions/positive"}
      ks: {$ref: "#/definitions/positive"}
      rho: {$ref: "#/definitions/positive"}
  preparation:
    type: object
    additionalProperties: false
    required: [n_disks]
    properties:
      n_disks: {type: integer, minimum: 2}
      fill_area_fraction: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 0.55}
      aspect_ratio: {$ref: "#/definitions/positive"}
      fill_speed: {$ref: "#/definitions/positive"}
      kn: {$ref: "#/definitions/positive"}
      damping_ratio: {$ref: "#/definitions/positive"}
      drag: {$ref: "#/definitions/positive"}
      compaction_rate: {$ref: "#/definitions/positive"}
      compaction_mu: {type: ["number", "null"], minimum: 0}
      stop_pressure: {$ref: "#/definitions/positive"}
      stop_tolerance: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
      stop_coordination: {$ref: "#/definitions/positive"}
      stop_speed: {$ref: "#/definitions/positive"}
      compaction_interval: {$ref: "#/definitions/positive"}
      compaction_max_time: {$ref: "#/definitions/positive"}
      relax_interval: {$ref: "#/definitions/positive"}
      relax_max_time: {$ref: "#/definitions/positive"}
      rest_speed: {$ref: "#/definitions/positive"}
      safety_factor: {$ref: "#/definitions/positive"}
      margin: {$ref: "#/definitions/positive"}
  threads:
    type: object
    additionalProperties: false
    required: [large, from_disks]
    properties:
      large: {type: integer, minimum: 1, maximum: 1024}
      from_disks: {type: integer, minimum: 1}
  samples:
    type: object
    additionalProperties: false
    required: [seeds]
    properties:
      seeds: {type: array, minItems: 1, items: {$ref: "#/definitions/seed"}, uniqueItems: true}
  strong:                     # `snakemake -j2 strong`: these sets' claims at these samples
    type: object
    additionalProperties: false
    required: [seeds, sets]
    properties:
      seeds: {type: array, minItems: 2, items: {$ref: "#/definitions/seed"}, uniqueItems: true}
      sets:
        type: array
        minItems: 1
        uniqueItems: true
        items: {enum: [friction, damping, divergence, size_check]}
  experiments:
    type: object
    additionalProperties: false
    required: [e_c, e_v, orientations, margin, allow_flagged, timing]
    properties:
      e_c: {type: number, not: {const: 0}}
      e_v: {type: array, minItems: 1, items: {$ref: "#/definitions/rate"}, uniqueItems: true}
      orientations:
        type: array
        minItems: 1
        uniqueItems: true
        items: {enum: [x, y]}
      margin: {$ref: "#/definitions/positive"}
      allow_flagged: {type: boolean}
      timing:
        type: array
        minItems: 1
        items: {$ref: "#/definitions/timing_row"}
  sets:
    type: object
    additionalProperties: false
    required: [friction, damping, divergence, size_check]
    properties:
      friction: &sweepset
        type: object
        additionalProperties: false
        required: [kv, mu]
        properties:
          kv: {type: array, minItems: 1, items: {$ref: "#/definitions/positive"}}
          mu: {type: array, minItems: 1, items: {type: number, minimum: 0}}
      damping: *sweepset
      divergence:
        type: object
        additionalProperties: false
        required: [kv, mu, e_v, times]
        properties:
          kv: {$ref: "#/definitions/positive"}
          mu: {type: number, minimum: 0}
          e_v: {type: array, minItems: 1, items: {$ref: "#/definitions/rate"}}
          times: {type: array, minItems: 1, items: {$ref: "#/definitions/positive"}}
          # the divergence runs' own step and scheme, over kv's timing row
          timing: {$ref: "#/definitions/timing_overlay"}
      size_check:
        type: object
        additionalProperties: false
        required: [kv, mu]
        properties:
          kv: {$ref: "#/definitions/positive"}
          mu: {type: number, minimum: 0}
  figure1:
    type: object
    additionalProperties: false
    required: [mu, kv, e_v, orientation, seed, time]
    properties:
      mu: {type: number, minimum: 0}
      kv: {$ref: "#/definitions/positive"}
      e_v: {$ref: "#/definitions/rate"}
      orientation: {enum: [x, y]}
      seed: {$ref: "#/definitions/seed"}
      time: {type: number, minimum: 0}
  calibration:
    type: object
    additionalProperties: false
    required: [target, mu, kv, stop_pressure, fit_degree, significant_digits, tolerance, enforce,
               sensitivity, overlap_limit, result]
    properties:
      target: {$ref: "#/definitions/positive"}
      mu: {type: number, minimum: 0}
      kv: {$ref: "#/definitions/positive"}
      stop_pressure: {type: array, minItems: 2, uniqueItems: true, items: {$ref: "#/definitions/positive"}}
      fit_degree: {type: integer, minimum: 1}
      significant_digits: {type: integer, minimum: 1, maximum: 6}
      tolerance: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
      enforce: {type: boolean}
      sensitivity:  # preparation parameter -> the values to try (floedem.runs.samples.Preparation)
        type: object
        propertyNames:
          enum: [n_disks, mean_diameter, rho, ks, pstar, kv, fill_area_fraction, aspect_ratio,
                 fill_speed, kn, damping_ratio, compaction_rate, compaction_mu, drag,
                 stop_pressure, stop_tolerance, stop_coordination, stop_speed,
                 compaction_interval, compaction_max_time, relax_interval, relax_max_time,
                 rest_speed, safety_factor, margin, size_distribution, size_ratio,
                 size_alpha, size_sigma]
        additionalProperties:
          type: array
          minItems: 1
          items:
            anyOf:
              - {type: number, minimum: 0}
              - {enum: [own, none, null]}   # compaction_mu: the sample's own friction
              - {enum: [eq9, power_law, lognormal]}   # size_distribution (floedem.runs.sizes)
      overlap_limit: {$ref: "#/definitions/positive"}
      result: {type: string}   # a path inside the project (check_programme)
  sensitivity:
    type: object
    additionalProperties: false
    required: [mu, kv, snapshots_per_interval, inertia_factor, window, stop_pressure_factor, n_disks]
    properties:
      mu: {type: number, minimum: 0}
      kv: {$ref: "#/definitions/positive"}
      snapshots_per_interval: {type: integer, minimum: 1}
      inertia_factor: {type: array, uniqueItems: true, items: {$ref: "#/definitions/positive"}}
      window:
        type: array
        uniqueItems: true
        items: {enum: [all, last, second_half]}
      stop_pressure_factor: {type: array, uniqueItems: true, items: {$ref: "#/definitions/positive"}}
      n_disks: {type: array, uniqueItems: true, items: {type: integer, minimum: 2}}
      readings:
        type: array
        uniqueItems: true
        items: {enum: [no_rotation, cap_previous, eq10_step, sphere_mass, ut_no_space]}
      recalibrate:
        type: array
        items:
          type: object
          additionalProperties: false
          required: [reading, stop_pressure]
          properties:
            reading: {enum: [no_rotation, cap_previous, eq10_step, sphere_mass, ut_no_space]}
            stop_pressure: {type: array, uniqueItems: true, minItems: 2,
                            items: {$ref: "#/definitions/positive"}}
      recalibration_threshold: {$ref: "#/definitions/positive"}
  claims:
    type: object
    additionalProperties: false
    required: [major_stress, coordination, origin, size, aspect_ratio, confidence, stress_floor,
               shape_aspect_ratio, shape_distance, network, orientation_bins, failing_step_error]
    properties:
      shape_aspect_ratio: {$ref: "#/definitions/positive"}
      shape_distance: {$ref: "#/definitions/positive"}
      network: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
      orientation_bins: {type: integer, minimum: 2}
      failing_step_error:
        type: array
        items:
          type: object
          additionalProperties: false
          required: [kv, error]
          properties:
            kv: {$ref: "#/definitions/positive"}
            error: {type: number, minimum: 0}
      major_stress: {$ref: "#/definitions/positive"}
      coordination: {$ref: "#/definitions/positive"}
      origin: {$ref: "#/definitions/positive"}
      size: {$ref: "#/definitions/positive"}
      aspect_ratio: {$ref: "#/definitions/positive"}
      confidence: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
      stress_floor: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
  convergence:
    type: object
    additionalProperties: false
    required: [mu, seed, n_disks, kv, ratios, safety_factors, bisection_steps, tolerance,
               margin, margins, margin_safety_factor, perturbations, perturbation_safety_factor,
               size_ratios, size_safety_factors, step_check_windows, blowup]
    properties:
      mu: {type: number, minimum: 0}
      seed: {$ref: "#/definitions/seed"}
      n_disks: {type: array, minItems: 1, uniqueItems: true, items: {type: integer, minimum: 16}}
      kv: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/definitions/positive"}}
      ratios: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/definitions/rate"}}
      timing_override:        # per kv: the study's own duration and interval
        type: array
        items:
          type: object
          additionalProperties: false
          required: [kv]
          properties:
            kv: {$ref: "#/definitions/positive"}
            duration: {$ref: "#/definitions/positive"}
            interval: {$ref: "#/definitions/positive"}
      safety_factors: &factors
        type: array
        minItems: 2
        uniqueItems: true
        items: {$ref: "#/definitions/positive"}
      bisection_steps: {type: integer, minimum: 0}
      tolerance: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
      margin: {$ref: "#/definitions/positive"}
      margins: {type: array, uniqueItems: true, items: {$ref: "#/definitions/positive"}}
      margin_safety_factor: {$ref: "#/definitions/positive"}
      perturbations:
        type: array
        uniqueItems: true
        items: {type: number, exclusiveMinimum: 0, maximum: 1.0e-3}
      perturbation_safety_factor: {$ref: "#/definitions/positive"}
      size_ratios: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/definitions/rate"}}
      size_safety_factors: *factors
      step_check_windows:
        type: array
        uniqueItems: true
        items: {type: number, exclusiveMinimum: 0, maximum: 1}
      implicit:               # the implicit scheme against the explicit cases' references
        type: object
        additionalProperties: false
        required: [kv, safety_factors, solvers]
        properties:
          kv: {type: array, uniqueItems: true, items: {$ref: "#/definitions/positive"}}
          safety_factors: *factors
          solvers:            # a solver: block, or {solver, safety_factors} with its own grid
            type: array
            minItems: 1
            items:
              oneOf:
                - {$ref: "#/definitions/solver"}
                - type: object
                  additionalProperties: false
                  required: [solver, safety_factors]
                  properties:
                    solver: {$ref: "#/definitions/solver"}
                    safety_factors: *factors
                    twins: {type: boolean}   # each run again from positions x (1 + the
                                             #   smallest perturbation): its chaos floor
      blowup:
        type: object
        additionalProperties: false
        required: [scan, bisection_steps, steps, energy_factor, reference_safety_factor,
                   vp_safety_factors, large_n, large_n_steps]
        properties:
          scan: *factors
          bisection_steps: {type: integer, minimum: 0}
          steps: {type: integer, minimum: 1}
          energy_factor: {type: number, exclusiveMinimum: 1}
          reference_safety_factor: {$ref: "#/definitions/positive"}
          vp_safety_factors: {type: array, items: {$ref: "#/definitions/positive"}}
          large_n: {type: integer, minimum: 16}
          large_n_steps: {type: integer, minimum: 1}
  size_convergence:
    description: the yield points against N, `snakemake -j2 size` (floedem.studies.size)
    type: object
    additionalProperties: false
    required: [mu, kv, n_disks, seeds, ratios, tolerance, confidence]
    properties:
      mu: {type: number, minimum: 0}
      kv: {$ref: "#/definitions/positive"}
      n_disks: {type: array, minItems: 2, uniqueItems: true, items: {type: integer, minimum: 16}}
      seeds: {type: array, minItems: 2, uniqueItems: true, items: {$ref: "#/definitions/seed"}}
      ratios: {type: array, minItems: 1, uniqueItems: true, items: {type: number}}
      tolerance: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
      confidence: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
  limit:
    description: the infinite-viscosity limit, `snakemake -j2 limit` (floedem.studies.limit)
    type: object
    additionalProperties: false
    required: [mu, kv, reference_kv, orientation, seeds, duration, interval, long_duration,
               implicit, explicit, noise_floor, tolerance, benchmark]
    properties:
      mu: {type: number, minimum: 0}
      kv: {type: array, minItems: 3, uniqueItems: true, items: {$ref: "#/definitions/positive"}}
      reference_kv: {$ref: "#/definitions/positive"}
      orientation: {enum: [x, y]}
      seeds: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/definitions/seed"}}
      duration: {$ref: "#/definitions/positive"}
      interval: {$ref: "#/definitions/positive"}
      long_duration: {$ref: "#/definitions/positive"}
      implicit:
        type: object
        additionalProperties: false
        required: [safety_factor, solver]
        properties:
          safety_factor: {$ref: "#/definitions/positive"}
          solver:
            allOf: [{$ref: "#/definitions/solver"}]
            required: [tolerance, max_sweeps, relaxation, fail_factor]
      explicit:
        type: object
        additionalProperties: false
        required: [safety_factor, runs]
        properties:
          safety_factor: {$ref: "#/definitions/positive"}
          runs:
            type: array
            items:
              type: object
              additionalProperties: false
              required: [kv, seeds]
              properties:
                kv: {$ref: "#/definitions/positive"}
                seeds: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/definitions/seed"}}
                ratios: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/definitions/rate"}}
      noise_floor: {type: number, minimum: 0}
      tolerance: {$ref: "#/definitions/positive"}
      benchmark:
        type: object
        additionalProperties: false
        properties:
          n: {type: integer, minimum: 2}
          duration: {$ref: "#/definitions/positive"}
          interval: {$ref: "#/definitions/positive"}
          safety_factor: {$ref: "#/definitions/positive"}
          reference_safety_factor: {$ref: "#/definitions/positive"}
  campaign:
    description: a user's campaign, `snakemake campaign` (floedem.workflow.campaigns)
    type: object
    additionalProperties: false
    required: [name, sets]
    properties:
      name: {type: string, pattern: "^[A-Za-z0-9][A-Za-z0-9_-]*$"}
      atlas:                  # also yield_atlas.nc: the fits on a grid of mu and kv, of
        oneOf: [{type: boolean},  # every set (true) or of the sets named
                {type: array, minItems: 1, items: {type: string}}]
      concentration:          # also concentration.csv: strength against the area fraction
        type: object
        additionalProperties: false
        required: [mu, kv, sets]
        properties:
          mu: {type: number, minimum: 0}
          kv: {type: number, exclusiveMinimum: 0}
          sets: {type: array, minItems: 1, items: {type: string}}  # one density each
      timing: {type: array, items: {$ref: "#/definitions/timing_row"}}
      sets: {type: array, minItems: 1, items: {$ref: "#/definitions/campaign_set"}}
