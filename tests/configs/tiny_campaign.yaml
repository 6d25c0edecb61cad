# A tiny campaign for the tests (tests/test_campaigns.py): a set the paper has not (mu = 0.7,
# kv = 500, floes of a power law), 60 disks, three ratios, one sample and orientation, four
# short intervals, and three looser densities of it at the ratios 1 and -1 (the strength
# against concentration); merged over config/config.yaml like any campaign.
campaign:
  name: tiny
  atlas: [stiff]              # also yield_atlas.nc (dims mu, kv), of this set
  concentration: {mu: 0.7, kv: 500, sets: [loose1, loose2, loose3, stiff]}
  timing:
    - {kv: 500, duration: 0.004, interval: 0.001, safety_factor: 3, scheme: implicit,
       solver: {tangential: implicit, max_sweeps: 10, fail_factor: .inf}}
  sets:
    - name: stiff
      mu: 0.7
      kv: 500
      n_disks: 60
      sizes: {distribution: power_law, alpha: 2.5, ratio: 3}
      ratios: [1.0, 0.0, -1.0]
      orientations: [x]
      seeds: [1]
    - {name: loose1, mu: 0.7, kv: 500, n_disks: 60, stop_pressure: 0.005, ratios: [1.0, -1.0],
       sizes: {distribution: power_law, alpha: 2.5, ratio: 3}, orientations: [x], seeds: [1]}
    - {name: loose2, mu: 0.7, kv: 500, n_disks: 60, stop_pressure: 0.01, ratios: [1.0, -1.0],
       sizes: {distribution: power_law, alpha: 2.5, ratio: 3}, orientations: [x], seeds: [1]}
    - {name: loose3, mu: 0.7, kv: 500, n_disks: 60, stop_pressure: 0.02, ratios: [1.0, -1.0],
       sizes: {distribution: power_law, alpha: 2.5, ratio: 3}, orientations: [x], seeds: [1]}
