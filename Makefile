# The two commands of a fresh machine: `make run` (main job) and `make test` (all tests).
PYTHON ?= python3.11
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: run test fmus bench dist clean

$(STAMP): requirements.txt pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet -r requirements.txt
	$(PY) -m pip install --quiet --no-deps --no-build-isolation -e .
	touch $(STAMP)

# The FMUs are rebuilt only when a declaration, a C source or the build code is newer than
# the last build (make clean, or deleting the stamp, forces one).
FMU_SOURCES := $(shell find fmu/models fmu/src fmu/include -type f) \
	src/wormgear/fmubuild.py src/wormgear/staged_build.py scripts/build_fmus.py
FMU_STAMP ?= fmu/build/.fmus-built

fmus: $(FMU_STAMP)

$(FMU_STAMP): $(STAMP) $(FMU_SOURCES)
	$(PY) scripts/build_fmus.py
	touch $(FMU_STAMP)

run: fmus
	$(VENV)/bin/wormgear simulate torsen-split-traction --out out

# in parallel on the cores there are (pytest-xdist), a test module per worker at a time
test: $(STAMP)
	$(PY) -m pytest -n auto --dist loadfile $(PYTEST_ARGS)

# The benchmark (a few minutes): writes docs/benchmark.md. BENCH_ARGS=--quick for a smoke run.
bench: $(STAMP)
	$(PY) scripts/bench.py $(BENCH_ARGS)

# The release artefacts in dist/: wheel (FMUs prebuilt), sdist, the six FMUs, the Modelica
# library zip, the FMI Cross-Check tree and SHA256SUMS (scripts/make_dist.py).
dist: $(STAMP)
	$(PY) scripts/make_dist.py --out dist

clean:
	rm -rf fmu/build out dist .pytest_cache
