# The atlas for continuum models: the yield curve at mu in {0.1, 0.3, 0.5, 0.7, 1.0} and kv in
# {25, 100, 2000} at the paper's preparation (eq. 9 sizes, the calibrated stop_pressure, N =
# 1000, the samples and strain-rate ratios of the programme; experiments.timing's rows), and at
# mu = 0.5, kv = 100 the yield curve at two other floe-size distributions and at four looser
# densities, for strength against concentration:
#   snakemake -j2 campaign --configfile config/campaigns/atlas.yaml
# makes results/campaigns/atlas/ (docs/running.md, "Your own campaign").
campaign:
  name: atlas
  atlas: [kv25, kv100, kv2000]   # yield_atlas.nc (dims mu, kv): the paper's preparation
  # concentration.csv: the isotropic and pure-shear points at five densities, from near the
  # jamming point (stop_pressure 0.0025) to the paper's densest state (kv100's mu = 0.5 curve)
  concentration:
    mu: 0.5
    kv: 100
    sets: [density1, density2, density3, density4, kv100]
  sets:
    - {name: kv25, mu: [0.1, 0.3, 0.5, 0.7, 1.0], kv: 25}
    - {name: kv100, mu: [0.1, 0.3, 0.5, 0.7, 1.0], kv: 100}
    - {name: kv2000, mu: [0.1, 0.3, 0.5, 0.7, 1.0], kv: 2000}
    # the other floe-size distributions (docs/model.md, section 8), d_max / d_min = 5 (eq. 9's
    # is sqrt 3), the same mean d^2, not recalibrated: their density is reported (fits.csv)
    - {name: power_law, mu: 0.5, kv: 100, sizes: {distribution: power_law, alpha: 2.5, ratio: 5}}
    - {name: lognormal, mu: 0.5, kv: 100, sizes: {distribution: lognormal, sigma: 0.5, ratio: 5}}
    # looser samples, loosest first: the stop criterion's pressure (units of kn, about the
    # mean overlap / d); the paper's is 0.0399
    - {name: density1, mu: 0.5, kv: 100, stop_pressure: 0.0025}
    - {name: density2, mu: 0.5, kv: 100, stop_pressure: 0.005}
    - {name: density3, mu: 0.5, kv: 100, stop_pressure: 0.01}
    - {name: density4, mu: 0.5, kv: 100, stop_pressure: 0.02}
