# The quick programme with the kv = 2000 time step far past its limit (safety factor 5.0;
# a flagged programme), an overlay of config/quick.yaml:
#   snakemake -j2 --configfile config/quick.yaml tests/configs/sf5.yaml
# stops at the aggregation with one error naming the flagged runs; with
# tests/configs/allow_flagged.yaml after it, every product marks them (tests/test_workflow.py).
# The timing list is written out whole (a list replaces the quick programme's), so the overlay
# does not depend on the text of a timing line. The kv = 2000 row pins the explicit scheme
# (the quick programme's kv = 2000 row is implicit, whose step the safety factor would scale
# instead): eq. (10) at 5 times its limit; the divergence runs' own step
# (sets.divergence.timing) the same.
experiments:
  timing:
    - {kv: 25, duration: 0.04, interval: 0.01, safety_factor: 30, scheme: implicit,
       solver: {tangential: implicit, max_sweeps: 20, fail_factor: .inf}}
    - {kv: 100, duration: 0.04, interval: 0.01, safety_factor: 0.2}
    - {kv: 2000, duration: 0.006, interval: 0.002, safety_factor: 5.0, scheme: explicit}
sets:
  divergence:
    timing: {safety_factor: 5.0, scheme: explicit}
