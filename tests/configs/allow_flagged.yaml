# The opt-in: flagged experiments carried into every product, marked flagged (floedem.flags).
experiments:
  allow_flagged: true
