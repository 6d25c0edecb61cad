# Set-up and the two main jobs. `make reproduce` runs the full reproduction, `make test` the
# tests; each first builds .venv from the pinned requirements (once, and again when they or
# the kernel change).
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.floedem-installed
KERNEL_FILES := $(wildcard kernel/cpp/* kernel/src/floedem/*.py kernel/src/floedem/*/*.py) kernel/pyproject.toml kernel/CMakeLists.txt workflow/schemas/config.schema.yaml

.PHONY: install reproduce quick test test-long test-slurm benchmarks time-programme liggghts siconos calibrate sensitivity report clean-venv

$(STAMP): requirements.lock $(KERNEL_FILES)
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -r requirements.lock
	$(BIN)/python -m pip install -q --no-build-isolation --no-deps --force-reinstall ./kernel
	touch $(STAMP)

install: $(STAMP)

reproduce: install
	$(BIN)/snakemake -j2

quick: install
	$(BIN)/snakemake -j2 --configfile config/quick.yaml

# The tests on every core (pytest-xdist; the workers share the programme runs that the
# workflow tests read, tests/workflow_runs.py), the slowest named at the end.
test: install
	$(BIN)/python -m pytest -q -n auto --dist worksteal --durations=15 tests

# The workflow targets end to end on the quick programme (pytest marker `long`: the flagged
# programme, the calibration, the size and limit targets, a campaign), beside `make test`.
test-long: install
	$(BIN)/python -m pytest -q -n auto --dist worksteal --durations=10 -m long tests

# The workflow through a real single-node SLURM (root: installs and starts the daemons).
test-slurm: install
	$(BIN)/python -m pytest -q -m slurm tests/test_slurm.py

benchmarks: install liggghts
	$(BIN)/snakemake -j2 benchmarks

# Every part of the programme's time: `snakemake -j2` in a fresh copy of the tree, to
# results/benchmarks/programme.json (docs/kernel.md); `make time-programme
# TIME_ARGS="--configfile config/quick.yaml"` times the quick programme.
time-programme: install
	$(BIN)/python kernel/tools/time_programme.py $(TIME_ARGS)

# LIGGGHTS, for the side-by-side benchmark (Debian package; as root, if missing)
liggghts: export DEBIAN_FRONTEND := noninteractive
liggghts:
	command -v liggghts >/dev/null || apt-get install -y --no-install-recommends liggghts \
	    || { apt-get update && apt-get install -y --no-install-recommends liggghts; }

# Siconos 4.4, the independent reference of the implicit scheme's step (Debian package, for
# Debian's own /usr/bin/python3; tests/test_kernel_implicit.py runs it in a subprocess)
siconos: export DEBIAN_FRONTEND := noninteractive
siconos:
	/usr/bin/python3 -c "import siconos.numerics" 2>/dev/null || apt-get install -y --no-install-recommends python3-siconos \
	    || { apt-get update && apt-get install -y --no-install-recommends python3-siconos; }

calibrate: install
	$(BIN)/snakemake -j2 calibrate

# the model-sensitivity study (not part of `all`: results/tables/model_sensitivity.csv)
sensitivity: install
	$(BIN)/snakemake -j2 sensitivity

# the report covers `all`, and the sensitivity study once it has been run
report: install
	$(BIN)/snakemake all $(if $(wildcard results/tables/model_sensitivity.csv),sensitivity) --report results/report.html

clean-venv:
	rm -rf $(VENV)
