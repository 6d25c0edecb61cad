"""The workflow layer: every function that reads the config, the config's meaning checked and
turned into jobs (``programme``), the studies' jobs (``convergence``), code hashes and job
logs (``support``). Everything below it takes typed records, never the config."""
