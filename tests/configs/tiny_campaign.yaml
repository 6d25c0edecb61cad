# A tiny campaign for the tests (tests/test_campaigns.py): a set the paper has not (mu = 0.7,
# kv = 500, floes of a power law), 60 disks, three ratios, one sample and orientation, four
# short intervals; merged over config/config.yaml like any campaign.
campaign:
  name: tiny
  atlas: true                 # also yield_atlas.nc (dims mu, kv)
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
