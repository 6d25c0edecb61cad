# An example campaign: your own sets beside the paper's programme, run with
#   snakemake -j2 campaign --configfile config/campaigns/example.yaml
# into results/campaigns/example/ (docs/running.md, "Your own campaign"). Merged over
# config/config.yaml: a set gives what it changes, the config gives the rest (the preparation,
# e_c, the samples, the timing rows of experiments.timing).
campaign:
  name: example
  timing:                     # rows for the kvs experiments.timing has not (its form); a kv
    # without a row takes the row of the nearest configured kv (log kv, the larger on a tie)
    - {kv: 500, duration: 0.03, interval: 0.002, safety_factor: 10, scheme: implicit,
       solver: {tangential: implicit, max_sweeps: 10, fail_factor: .inf}}
  sets:
    - name: stiff_floes       # a friction and viscosity the paper has not, floes of a power law
      mu: 0.7
      kv: 500
      sizes: {distribution: power_law, alpha: 2.5, ratio: 5}
      ratios: [1.0, 0.5, 0.0, -0.5, -1.0]
      seeds: [1, 2]
    - name: lognormal_friction   # the friction set's frictions at a lognormal size distribution
      role: friction
      mu: [0.1, 0.5, 1.0]
      kv: 100
      sizes: {distribution: lognormal, sigma: 0.4, ratio: 4}
