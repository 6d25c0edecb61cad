# The whole programme at ten samples instead of the paper's three: merged over config.yaml by
# `snakemake -j2 --configfile config/ten_samples.yaml` (every product, the same paths; the
# claims at ten samples of the friction, damping and divergence sets alone, beside the
# three-sample products: `snakemake -j2 strong`).
samples:
  seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]
