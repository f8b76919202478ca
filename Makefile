# fishway-mps: `make plunging` (main job) and `make test` (test suite) set themselves up.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: test openfoam plunging streaming fishway vof_convergence vof_cascade dam_break accuracy bench lint clean

# interFoam reference: cell size (m) and MPI ranks of the VOF runs made by make plunging / streaming.
VOF_DX ?= 0.01
VOF_NP ?= 1
# One scene override for both solvers, e.g. SET='effects.turbulence={model="k_epsilon"}' (the same
# RANS closure in MPS and interFoam).
SET ?=
# One extra scene override for the interFoam case only, e.g. VOF_SET='effects.turbulence={model="k_omega_sst"}'
# (the mesh-converged RANS reference; the report then says the closures differ).
VOF_SET ?=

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
# OpenFOAM tests run too: a missing interFoam fails them instead of skipping them.
test: $(STAMP) openfoam
	FISHWAY_REQUIRE_OPENFOAM=1 $(PY) -m pytest -q

# Main job: the plunging pool-and-weir fishway (seed Fig. 4): 24 s of MPS (results/plunging/mps),
# 24 s of interFoam on the same scene (results/plunging/vof), their comparison (results/plunging/
# report.md, report.html, comparison.json, pictures/) and the validation tests on regime and surface.
# An interrupted run is resumed from its checkpoint by running the target again.
plunging: $(STAMP) openfoam
	@$(MAKE) --no-print-directory fishway CASE=plunging

streaming: $(STAMP) openfoam
	@$(MAKE) --no-print-directory fishway CASE=streaming

fishway:
	@mkdir -p results/$(CASE)
	@if [ -f results/$(CASE)/mps.new/checkpoint.npz ]; then \
	  echo "resuming the interrupted MPS run in results/$(CASE)/mps.new"; \
	  $(PY) -m mps run --resume results/$(CASE)/mps.new; \
	else \
	  rm -rf results/$(CASE)/mps.new; $(PY) -m mps run scenes/$(CASE).toml --out results/$(CASE)/mps.new \
	    $(if $(SET),--set '$(SET)'); \
	fi
	rm -rf results/$(CASE)/mps.prev; if [ -d results/$(CASE)/mps ]; then mv results/$(CASE)/mps results/$(CASE)/mps.prev; fi
	mv results/$(CASE)/mps.new results/$(CASE)/mps
	@[ -f results/$(CASE)/mps/fishway.json ] || $(PY) -m mps analyse results/$(CASE)/mps
	@if [ -f results/$(CASE)/vof.new/case.json ]; then \
	  echo "resuming the interrupted interFoam run in results/$(CASE)/vof.new"; \
	else \
	  rm -rf results/$(CASE)/vof.new; \
	  $(PY) -m openfoam_cases build scenes/$(CASE).toml --dx $(VOF_DX) --out results/$(CASE)/vof.new \
	    $(if $(SET),--set '$(SET)') $(if $(VOF_SET),--set '$(VOF_SET)'); \
	fi
	$(PY) -m openfoam_cases run results/$(CASE)/vof.new --np $(VOF_NP)
	rm -rf results/$(CASE)/vof.prev; if [ -d results/$(CASE)/vof ]; then mv results/$(CASE)/vof results/$(CASE)/vof.prev; fi
	mv results/$(CASE)/vof.new results/$(CASE)/vof
	-$(PY) -m compare results/$(CASE)/mps results/$(CASE)/vof --out results/$(CASE)
	MPS_RESULTS=results $(PY) -m pytest -q -s -m validation tests/test_validation_results.py -k "$(CASE) and not converges and not cascade"; \
	status=$$?; \
	echo "results: results/$(CASE)/report.md (and report.html, comparison.json, pictures/)"; \
	echo "         results/$(CASE)/mps/ (MPS: fishway.json, series.csv, summary.json, pictures/, frames.pvd for ParaView)"; \
	echo "         results/$(CASE)/vof/ (interFoam dx = $(VOF_DX) m: summary.json, series.csv, pictures/, case.foam for ParaView)"; \
	exit $$status

# The interFoam mesh check: CASE again at half of VOF_DX (results/CASE/vof_fine), then the test that
# the developed discharge of the two meshes agrees.  Run after make CASE.
vof_convergence: $(STAMP) openfoam
	@if [ ! -f results/$(CASE)/vof_fine.new/case.json ]; then \
	  rm -rf results/$(CASE)/vof_fine.new; \
	  $(PY) -m openfoam_cases build scenes/$(CASE).toml --dx $$($(PY) -c "print($(VOF_DX) / 2)") \
	    --out results/$(CASE)/vof_fine.new $(if $(SET),--set '$(SET)') $(if $(VOF_SET),--set '$(VOF_SET)'); \
	fi
	$(PY) -m openfoam_cases run results/$(CASE)/vof_fine.new --np $(VOF_NP)
	rm -rf results/$(CASE)/vof_fine; mv results/$(CASE)/vof_fine.new results/$(CASE)/vof_fine
	MPS_RESULTS=results $(PY) -m pytest -q -s -m validation tests/test_validation_results.py -k "converges and $(CASE)"

# The cascade cross-check of the periodic pool (issue 4): 5 pools in a row with an inflow equal to
# results/CASE/vof's discharge and a free overfall (results/CASE/vof_cascade), then the test that the
# middle pool's mean surface and discharge match the periodic pool's.  Run after make CASE.
vof_cascade: $(STAMP) openfoam
	@if [ ! -f results/$(CASE)/vof_cascade.new/case.json ]; then \
	  rm -rf results/$(CASE)/vof_cascade.new; \
	  $(PY) -m openfoam_cases build scenes/$(CASE).toml --dx $(VOF_DX) --cascade 5 --match results/$(CASE)/vof \
	    --out results/$(CASE)/vof_cascade.new; \
	fi
	$(PY) -m openfoam_cases run results/$(CASE)/vof_cascade.new
	rm -rf results/$(CASE)/vof_cascade; mv results/$(CASE)/vof_cascade.new results/$(CASE)/vof_cascade
	MPS_RESULTS=results $(PY) -m pytest -q -s -m validation tests/test_validation_results.py -k "cascade and $(CASE)"

dam_break: $(STAMP)
	$(PY) -m mps run scenes/dam_break.toml --out results/dam_break.new
	rm -rf results/dam_break.prev; if [ -d results/dam_break ]; then mv results/dam_break results/dam_break.prev; fi
	mv results/dam_break.new results/dam_break
	MPS_RESULTS=results $(PY) -m pytest -q -s -m validation tests/test_validation_results.py -k dam_break
	@echo "results: results/dam_break/ (series.csv, summary.json, frames.pvd for ParaView)"

# What accuracy costs in time: resolution sweeps of both solvers (dam break against Martin & Moyce,
# the plunging fishway against each solver's finest run) and the MPS options, one case per core
# -> results/accuracy/report.md (html, accuracy.json, plots); figures into bench/results.json.
# About 40 minutes on 2 cores; finished cases are reused, so an interrupted sweep resumes.
# ACCURACY_ARGS: e.g. --scheduler tcp://host:8786 (a Dask cluster), --scenes plunging streaming, --quick.
ACCURACY_ARGS ?=
accuracy: $(STAMP) openfoam
	$(PY) -m compare.accuracy --out results/accuracy --record bench/results.json $(ACCURACY_ARGS)

# Benchmarks: dam break at several resolutions -> bench/results.json; the full 24 s fishway runs
# -> bench/fishway.json (plunging three times, its median reported: this machine's speed drifts);
# the interFoam plunging reference at two mesh sizes -> bench/results.json.
bench: $(STAMP) openfoam
	$(PY) bench/bench_dam_break.py --out bench/results.json
	$(PY) bench/bench_fishway.py --scenes plunging --repeats 3 --out bench/fishway.json
	$(PY) bench/bench_fishway.py --scenes streaming --out bench/fishway.json
	$(PY) bench/bench_vof.py --scene plunging --dx 0.01 0.005 --out bench/results.json

lint: $(STAMP)
	$(VENV)/bin/ruff check mps openfoam_cases compare tests bench

clean:
	rm -rf results .pytest_cache
