# fishway-mps: `make plunging` (main job) and `make test` (test suite) set themselves up.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: test plunging dam_break bench lint clean

$(STAMP): requirements.txt
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements.txt
	touch $(STAMP)

# The test suite (fast versions of the physics checks; CI runs this through .ci/run).
test: $(STAMP)
	$(PY) -m pytest -q

# Main job.  Until the fishway arrives (issue 3) it runs the MPS dam break at full resolution and
# validates it against Martin & Moyce (1952).
plunging: dam_break

dam_break: $(STAMP)
	$(PY) -m mps run scenes/dam_break.toml --out results/dam_break.new
	rm -rf results/dam_break.prev; if [ -d results/dam_break ]; then mv results/dam_break results/dam_break.prev; fi
	mv results/dam_break.new results/dam_break
	MPS_RESULTS=results $(PY) -m pytest -q -s -m validation tests/test_validation_results.py
	@echo "results: results/dam_break/ (series.csv, summary.json, frames.pvd for ParaView)"

# Benchmarks: dam break at several resolutions -> bench/results.json
bench: $(STAMP)
	$(PY) bench/bench_dam_break.py --out bench/results.json

lint: $(STAMP)
	$(VENV)/bin/ruff check mps tests bench

clean:
	rm -rf results .pytest_cache
