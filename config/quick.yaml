# A small programme for a first look and for CI: every final product in a few minutes.
# Merged over config.yaml by `--configfile config/quick.yaml`; sets every key it changes.
preparation:
  n_disks: 200
samples:
  seeds: [1]

experiments:
  e_c: 0.02
  e_v: [0.02, 0.0, -0.02]
  orientations: [x, y]
  margin: 0.1
  timing:
    - {kv: 25, duration: 0.04, interval: 0.01, safety_factor: 0.5}
    - {kv: 100, duration: 0.04, interval: 0.01, safety_factor: 0.5}
    - {kv: 2000, duration: 0.006, interval: 0.002, safety_factor: 0.3}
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
calibration:
  target: 6.9
  mu: 0.5
  kv: 100
  stop_pressure: [0.03, 0.08]
  sensitivity:
    kn: [1.0e+6]
  overlap_limit: 0.05
  result: results/calibration/calibration.csv
