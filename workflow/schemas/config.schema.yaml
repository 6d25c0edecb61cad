$schema: "https://json-schema.org/draft/2020-12/schema"
description: floedem programme (config/config.yaml); every key is required.
type: object
definitions:
  positive: {type: number, exclusiveMinimum: 0}
  rate: {type: number}
required: [constants, preparation, samples, experiments, sets, figure1, calibration]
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
  samples:
    type: object
    additionalProperties: false
    required: [seeds]
    properties:
      seeds: {type: array, minItems: 1, items: {type: integer, minimum: 0}, uniqueItems: true}
  experiments:
    type: object
    additionalProperties: false
    required: [e_c, e_v, orientations, margin, timing]
    properties:
      e_c: {type: number, not: {const: 0}}
      e_v: {type: array, minItems: 1, items: {$ref: "#/definitions/rate"}, uniqueItems: true}
      orientations:
        type: array
        minItems: 1
        uniqueItems: true
        items: {enum: [x, y]}
      margin: {$ref: "#/definitions/positive"}
      timing:
        type: array
        minItems: 1
        items:
          type: object
          additionalProperties: false
          required: [kv, duration, interval, safety_factor]
          properties:
            kv: {$ref: "#/definitions/positive"}
            duration: {$ref: "#/definitions/positive"}
            interval: {$ref: "#/definitions/positive"}
            safety_factor: {$ref: "#/definitions/positive"}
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
      seed: {type: integer, minimum: 0}
      time: {type: number, minimum: 0}
  calibration:
    type: object
    additionalProperties: false
    required: [target, mu, kv, stop_pressure, sensitivity, overlap_limit, result]
    properties:
      target: {$ref: "#/definitions/positive"}
      mu: {type: number, minimum: 0}
      kv: {$ref: "#/definitions/positive"}
      stop_pressure: {type: array, minItems: 1, items: {$ref: "#/definitions/positive"}}
      sensitivity:
        type: object
        additionalProperties: {type: array, minItems: 1, items: {type: number, minimum: 0}}
      overlap_limit: {$ref: "#/definitions/positive"}
      result: {type: string}
