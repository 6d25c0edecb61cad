# The atlas for continuum models: the yield curve at mu in {0.1, 0.3, 0.5, 0.7, 1.0} and kv in
# {25, 100, 2000} at the paper's preparation (eq. 9 sizes, the calibrated stop_pressure, N =
# 1000, the samples and strain-rate ratios of the programme; experiments.timing's rows):
#   snakemake -j2 campaign --configfile config/campaigns/atlas.yaml
# makes results/campaigns/atlas/ (docs/running.md, "Your own campaign"). One set per kv, its
# curves the frictions.
campaign:
  name: atlas
  atlas: true                 # also yield_atlas.nc (dims mu, kv)
  sets:
    - {name: kv25, mu: [0.1, 0.3, 0.5, 0.7, 1.0], kv: 25}
    - {name: kv100, mu: [0.1, 0.3, 0.5, 0.7, 1.0], kv: 100}
    - {name: kv2000, mu: [0.1, 0.3, 0.5, 0.7, 1.0], kv: 2000}
