# fishway-mps: `make plunging` (main job) and `make test` (test suite) set themselves up.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: test openfoam plunging streaming plunging_references regime_map case-check vof_convergence vof_cascade dam_break accuracy accuracy-docs hard_cases hard_cases-docs bench status lint clean

# interFoam reference: cell size (m) and MPI ranks of the VOF runs made by make plunging / streaming.
VOF_DX ?= 0.01
VOF_NP ?= 1
# One scene override for both solvers, e.g. SET='effects.turbulence={model="k_epsilon"}' (the same
# RANS closure in MPS and interFoam).
SET ?=
# One extra scene override for the interFoam case only, e.g. VOF_SET='effects.turbulence={model="k_omega_sst"}'
# (the mesh-converged RANS reference; the report then says the closures differ).
VOF_SET ?=
# The case of vof_convergence and vof_cascade: plunging or streaming.
CASE ?= plunging

# These reach the tools through the environment as typed (compare/pipeline.py reads and checks
# them), never pasted into a shell word or Python source: a value cannot run commands.
export FISHWAY_VOF_DX := $(value VOF_DX)
export FISHWAY_VOF_NP := $(value VOF_NP)
export FISHWAY_SET := $(value SET)
export FISHWAY_VOF_SET := $(value VOF_SET)
unexport VOF_DX VOF_NP SET VOF_SET
FISHWAY_CASE := $(filter plunging streaming,$(value CASE))

$(STAMP): requirements.txt
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements.txt
	touch $(STAMP)

# OpenFOAM v1912 from Debian's openfoam package, installed when interFoam is missing (as root).
openfoam:
	@command -v interFoam >/dev/null 2>&1 || { \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	    echo "interFoam not found: installing OpenFOAM v1912 (Debian package openfoam) ..."; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq openfoam >/dev/null || exit 1; \
	  else \
	    echo "interFoam not found: install OpenFOAM v1912 (Debian/Ubuntu: sudo apt-get install openfoam), then run make again" >&2; \
	    exit 1; \
	  fi; }

# The test suite (fast versions of the physics checks; CI runs this through .ci/run).  The
# OpenFOAM tests run too: a missing interFoam fails them instead of skipping them.  TEST_WORKERS
# processes share the tests (pytest-xdist, each idle worker takes tests from the busiest): much of
# the suite is serial (numba's compiles, interFoam on one rank, Python), so two on 2 cores take
# 12 minutes where one takes 18.
TEST_WORKERS ?= 2
export FISHWAY_TEST_WORKERS := $(value TEST_WORKERS)
unexport TEST_WORKERS
test: $(STAMP) openfoam
	@case "$$FISHWAY_TEST_WORKERS" in ''|*[!0-9]*|0) \
	  echo "TEST_WORKERS: '$$FISHWAY_TEST_WORKERS' is not a number of worker processes (1, 2, ...)" >&2; exit 2;; esac
	FISHWAY_REQUIRE_OPENFOAM=1 $(PY) -m pytest -q -n "$$FISHWAY_TEST_WORKERS" --dist worksteal

# Main job: the plunging pool-and-weir fishway (seed Fig. 4): 24 s of MPS (results/plunging/mps),
# 24 s of interFoam on the same scene (results/plunging/vof), their comparison (results/plunging/
# report.md, report.html, comparison.json, pictures/) and the validation tests on regime and surface.
# Run it again after an interruption: finished stages are reused, the interrupted one resumes.
plunging streaming: $(STAMP) openfoam
	$(PY) -m compare.pipeline scenes/$@.toml --out results/$@
	@MPS_RESULTS=results $(PY) -m pytest -q -s -m validation tests/test_validation_results.py \
	  -k "$@ and not converges and not cascade"; status=$$?; \
	echo "results: results/$@/report.md (and report.html, comparison.json, pictures/)"; \
	echo "         results/$@/mps/ (MPS: fishway.json, series.csv, summary.json, pictures/, frames.pvd for ParaView)"; \
	echo "         results/$@/vof/ (interFoam: summary.json, series.csv, pictures/, case.foam for ParaView)"; \
	exit $$status

# The plunging pool against the published references across closures and resolution: the
# scene's pairing, k-epsilon in both solvers, Smagorinsky in both, interFoam's k-omega SST, and the
# scene's at 5 mm, eight runs as a sweep (one case per core; finished cases reused) ->
# results/plunging_references/report.md (which gap is the method's, the closure's, the
# resolution's).  About 30 minutes on 2 cores.
# REFERENCES_ARGS: e.g. --scheduler tcp://host:8786 (a Dask cluster), --workers 1.
REFERENCES_ARGS ?=
plunging_references: $(STAMP) openfoam
	$(PY) -m compare.reference_gaps --out results/plunging_references $(REFERENCES_ARGS)

# The regime map: the periodic pool's water raised in 8 levels from plunging to streaming flow and
# lowered back, each level from the developed state of the one before, at slopes 1/10, 1/15 and
# 1/20, in MPS and interFoam, each branch twice (a perturbed start: the scatter) ->
# results/regime_map/report.md, regime_map.json, regime_map.png (transition Qt per branch, the
# transitional band, hysteresis).  One branch per core (or a Dask cluster); finished levels
# reused, so running it again resumes.  About 2.5 hours on 2 cores.
# REGIME_ARGS: e.g. --scheduler tcp://host:8786, --repeats 3, --slopes 0.1 0.05, --report-only.
REGIME_ARGS ?=
regime_map: $(STAMP) openfoam
	$(PY) -m compare.regime_map --out results/regime_map $(REGIME_ARGS)

case-check:
	@[ -n "$(FISHWAY_CASE)" ] || { echo "CASE must be plunging or streaming" >&2; exit 2; }

# The interFoam mesh check: CASE again at half of VOF_DX (results/CASE/vof_fine), then the test that
# the developed discharge of the two meshes agrees.  Run after make CASE.
vof_convergence: $(STAMP) openfoam case-check
	$(PY) -m compare.pipeline scenes/$(FISHWAY_CASE).toml --out results/$(FISHWAY_CASE) --stage vof_fine
	MPS_RESULTS=results $(PY) -m pytest -q -s -m validation tests/test_validation_results.py \
	  -k "converges and $(FISHWAY_CASE)"

# The cascade cross-check of the periodic pool (issue 4): 5 pools in a row with an inflow equal to
# results/CASE/vof's discharge and a free overfall (results/CASE/vof_cascade), then the test that the
# middle pool's mean surface and discharge match the periodic pool's.  Run after make CASE.
vof_cascade: $(STAMP) openfoam case-check
	$(PY) -m compare.pipeline scenes/$(FISHWAY_CASE).toml --out results/$(FISHWAY_CASE) --stage vof_cascade
	MPS_RESULTS=results $(PY) -m pytest -q -s -m validation tests/test_validation_results.py \
	  -k "cascade and $(FISHWAY_CASE)"

dam_break: $(STAMP)
	$(PY) -m compare.pipeline scenes/dam_break.toml --out results/dam_break --stage mps
	MPS_RESULTS=results $(PY) -m pytest -q -s -m validation tests/test_validation_results.py -k dam_break
	@echo "results: results/dam_break/ (series.csv, summary.json, frames.pvd for ParaView)"

# What accuracy costs in time: resolution sweeps of both solvers (dam break against Martin & Moyce,
# the plunging fishway against each solver's finest run) and the MPS options, one case per core
# -> results/accuracy/report.md (html, accuracy.json, plots); figures into bench/results.json.
# About 40 minutes on 2 cores; finished cases are reused, so an interrupted sweep resumes.
# ACCURACY_ARGS: e.g. --scheduler tcp://host:8786 (a Dask cluster), --scenes plunging streaming, --quick.
ACCURACY_ARGS ?=
export FISHWAY_ACCURACY_ARGS := $(value ACCURACY_ARGS)
unexport ACCURACY_ARGS
accuracy: $(STAMP) openfoam
	$(PY) -m compare.accuracy --out results/accuracy --record bench/results.json

# Hard cases stay stable: every hard case (the Lobovsky et al. 2014 dam break and its wall pressure
# sensors, a 20 s still tank, a column into a shallow layer, the plunging fishway at two spacings, the
# dam break at three) with every stabilisation option -> results/hard_cases/report.md, summary.json,
# lobovsky/<option>/pressure.csv.  About 40 minutes on 2 cores; finished cases are reused (it resumes).
hard_cases: $(STAMP)
	$(PY) -m compare.hard_cases --out results/hard_cases

# The committed hard-case report (docs/hard_cases/, shown by docs/hard_cases.md): the last make hard_cases'.
hard_cases-docs:
	@test -f results/hard_cases/report.md || { echo "error: results/hard_cases/report.md: run make hard_cases first" >&2; exit 2; }
	mkdir -p docs/hard_cases
	cp results/hard_cases/report.md results/hard_cases/summary.json results/hard_cases/*.png docs/hard_cases/

# The committed accuracy report (docs/accuracy/, shown by docs/accuracy.md): the last make accuracy's.
accuracy-docs:
	@test -f results/accuracy/report.md || { echo "error: results/accuracy/report.md: run make accuracy first" >&2; exit 2; }
	mkdir -p docs/accuracy
	cp results/accuracy/report.md results/accuracy/*_error_vs_time.png docs/accuracy/

# Benchmarks: the dam break from 1e3 to 1e6 particles on 1 and 2 threads, the same window at each
# size -> bench/results.json and its table in docs/speed.md; the full 24 s fishway runs
# -> bench/fishway.json (plunging three times, its median reported: this machine's speed drifts);
# the interFoam plunging reference at two mesh sizes -> bench/results.json.
bench: $(STAMP) openfoam
	$(PY) -m bench.bench_dam_break --out bench/results.json --docs docs/speed.md
	$(PY) -m bench.bench_fishway --scenes plunging --repeats 3 --out bench/fishway.json
	$(PY) -m bench.bench_fishway --scenes streaming --out bench/fishway.json
	$(PY) -m bench.bench_fishway_levels --out bench/fishway.json --docs docs/speed.md
	$(PY) -m bench.bench_vof --scene plunging --dx 0.01 0.005 --out bench/results.json

# README's "Where it stands": the figures of results/ (whatever make plunging, make streaming and
# make dam_break left there) into docs/status.json, then the table from it and bench/*.json.
status: $(STAMP)
	$(PY) -m compare.status record --results results

lint: $(STAMP)
	$(VENV)/bin/ruff check fishway mps openfoam_cases compare tests bench

clean:
	rm -rf results .pytest_cache
