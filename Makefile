# fishway-mps: `make plunging` (main job) and `make test` (test suite) set themselves up.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: test plunging streaming fishway dam_break bench lint clean

$(STAMP): requirements.txt
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements.txt
	touch $(STAMP)

# The test suite (fast versions of the physics checks; CI runs this through .ci/run).
test: $(STAMP)
	$(PY) -m pytest -q

# Main job: the plunging pool-and-weir fishway (seed Fig. 4), 24 s of MPS, its analysis
# (results/plunging/fishway.json, pictures/) and the validation tests on regime and surface.
# An interrupted run is resumed from its checkpoint by running the target again.
plunging: $(STAMP)
	@$(MAKE) --no-print-directory fishway CASE=plunging

streaming: $(STAMP)
	@$(MAKE) --no-print-directory fishway CASE=streaming

fishway:
	@if [ -f results/$(CASE).new/checkpoint.npz ]; then \
	  echo "resuming the interrupted run in results/$(CASE).new"; \
	  $(PY) -m mps run --resume results/$(CASE).new; \
	else \
	  rm -rf results/$(CASE).new; $(PY) -m mps run scenes/$(CASE).toml --out results/$(CASE).new; \
	fi
	rm -rf results/$(CASE).prev; if [ -d results/$(CASE) ]; then mv results/$(CASE) results/$(CASE).prev; fi
	mv results/$(CASE).new results/$(CASE)
	@[ -f results/$(CASE)/fishway.json ] || $(PY) -m mps analyse results/$(CASE)
	MPS_RESULTS=results $(PY) -m pytest -q -s -m validation tests/test_validation_results.py -k $(CASE); \
	status=$$?; \
	echo "results: results/$(CASE)/ (fishway.json, series.csv, summary.json, pictures/*.png, frames.pvd for ParaView)"; \
	exit $$status

dam_break: $(STAMP)
	$(PY) -m mps run scenes/dam_break.toml --out results/dam_break.new
	rm -rf results/dam_break.prev; if [ -d results/dam_break ]; then mv results/dam_break results/dam_break.prev; fi
	mv results/dam_break.new results/dam_break
	MPS_RESULTS=results $(PY) -m pytest -q -s -m validation tests/test_validation_results.py -k dam_break
	@echo "results: results/dam_break/ (series.csv, summary.json, frames.pvd for ParaView)"

# Benchmarks: dam break at several resolutions -> bench/results.json; the full 24 s fishway runs
# -> bench/fishway.json.
bench: $(STAMP)
	$(PY) bench/bench_dam_break.py --out bench/results.json
	$(PY) bench/bench_fishway.py --out bench/fishway.json

lint: $(STAMP)
	$(VENV)/bin/ruff check mps tests bench

clean:
	rm -rf results .pytest_cache
