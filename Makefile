# Quick start:   make demo    (set up .venv, convert the bundled tanker, print its summary)
#                make test    (set up .venv with the test extras, run the test suite)
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
DEMO   := build/demo

.PHONY: demo test lint venv test-venv system-deps clean bench

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(VENV)/.installed: $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --quiet -e .
	touch $@

$(VENV)/.installed-test: $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $@

venv: $(VENV)/.installed
test-venv: $(VENV)/.installed-test

# The main job on the bundled MSS tanker (WAMIT): convert, fit the fluid memory, simulate 20 min (DP)
# in JONSWAP head seas, plot, and export to MSS.
demo: $(VENV)/.installed
	mkdir -p $(DEMO)
	$(BIN)/hydro2vessel convert sample_data/mss-tanker-wamit/tanker.out -o $(DEMO)/tanker.nc \
		--particulars sample_data/mss-tanker-wamit/particulars.toml
	$(BIN)/hydro2vessel info $(DEMO)/tanker.nc
	$(BIN)/hydro2vessel fit $(DEMO)/tanker.nc -o $(DEMO)/tanker_fit.nc --report $(DEMO)/fit.json
	$(BIN)/hydro2vessel simulate sample_data/mss-tanker-wamit/demo_scenario.toml \
		--vessel $(DEMO)/tanker_fit.nc -o $(DEMO)/run.nc
	$(BIN)/hydro2vessel plot rao $(DEMO)/tanker.nc -o $(DEMO)/rao.png
	$(BIN)/hydro2vessel plot fit $(DEMO)/tanker_fit.nc -o $(DEMO)/fit.png
	$(BIN)/hydro2vessel plot timeseries $(DEMO)/run.nc -o $(DEMO)/timeseries.png
	$(BIN)/hydro2vessel export mss $(DEMO)/tanker_fit.nc -o $(DEMO)/tanker.mat --abc $(DEMO)/tankerABC.mat
	$(BIN)/hydro2vessel report $(DEMO)/tanker_fit.nc -o $(DEMO)/tanker.html
	@echo "demo outputs in $(DEMO)/"

# GNU Octave checks that MSS exports load outside Python; installed when we may (root), else
# those tests skip and say why.
system-deps:
	@if ! command -v octave-cli >/dev/null 2>&1; then \
		if [ "$$(id -u)" = "0" ] && command -v apt-get >/dev/null 2>&1; then \
			echo "installing GNU Octave (octave-cli) for the MSS export tests"; \
			apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends octave >/dev/null; \
		else echo "note: octave-cli not installed (needs root and apt-get); the Octave tests will skip"; fi; \
	fi

# ruff on the package, tests and benchmarks; mypy on fitting/ and formats/ (rules: pyproject.toml)
lint: $(VENV)/.installed-test
	$(BIN)/ruff check hydro2vessel tests benchmarks
	$(BIN)/mypy hydro2vessel/fitting $(wildcard hydro2vessel/formats)

test: $(VENV)/.installed-test system-deps
	$(BIN)/python -m pytest -q

bench: $(VENV)/.installed-test
	$(BIN)/python benchmarks/parse_wamit.py
	$(BIN)/python benchmarks/parse_veres.py
	$(BIN)/python benchmarks/fit.py
	$(BIN)/python benchmarks/simulate.py
	$(BIN)/python benchmarks/batch.py

clean:
	rm -rf $(VENV) build
