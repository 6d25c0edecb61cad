# The quick programme with the kv = 2000 time step far past its limit (safety factor 5.0;
# a flagged programme), an overlay of config/quick.yaml:
#   snakemake -j2 --configfile config/quick.yaml tests/configs/sf5.yaml
# stops at the aggregation with one error naming the flagged runs; with
# tests/configs/allow_flagged.yaml after it, every product marks them (tests/test_workflow.py).
# The timing list is written out whole (a list replaces the quick programme's), so the overlay
# does not depend on the text of a timing line. The config has no key for the integration
# scheme yet (the explicit scheme is the only one): pin it here when one is added.
experiments:
  timing:
    - {kv: 25, duration: 0.04, interval: 0.01, safety_factor: 0.3}
    - {kv: 100, duration: 0.04, interval: 0.01, safety_factor: 0.2}
    - {kv: 2000, duration: 0.006, interval: 0.002, safety_factor: 5.0}
