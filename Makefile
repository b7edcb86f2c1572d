# The project's one entry point. On a fresh clone: `make demo` or `make test`.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: demo test validate build fmus ssp traces bench clean

$(STAMP): pyproject.toml
	tools/system-deps
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e ".[dev]"
	touch $(STAMP)

fmus: $(STAMP)
	$(PY) -m fmus.build

ssp: fmus
	$(PY) -m orchestration.ssp.package

# the sources byte-compiled, as pip does for what it installs (an editable install is not): with
# PYTHONDONTWRITEBYTECODE set, as on our machines, each start compiled them again (0.13 s a run)
build: fmus ssp
	$(PY) -m compileall -q orchestration fmus

# our components' reference socket traces of every scenario (build/traces), for `adcs-cosim test-fmu`
traces: ssp
	$(PY) -m orchestration.cli traces

test: build
	$(PY) -m pytest -q

demo: build
	$(PY) -m orchestration.cli run conasat-nominal --out out/conasat-nominal

# the papers' full validation (docs/validation.md and docs/validation/*.png), then the slow tests
validate: build
	$(PY) -m orchestration.validation
	$(PY) -m pytest -q -m slow

# speed benchmarks (benchmarks/README.md), Basilisk side by side
bench: build
	$(PY) -m pip install --quiet -e ".[bench]"
	$(PY) benchmarks/nominal_speed.py
	$(PY) benchmarks/fmi_overhead.py
	$(PY) benchmarks/memory.py

clean:
	rm -rf build out
