# flatquat: the two commands a new user needs are `make codegen` and `make test`.
# Every target creates the local virtual environment .venv and installs the project into it (editable) when missing.

PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
FQ     := $(VENV)/bin/flatquat
STAMP  := $(VENV)/.installed
# The bindings compile generated_c/, the controller core and the simulation's C: rebuild them whenever those change.
C_SOURCES := $(wildcard generated_c/*.c generated_c/*.h firmware_shim/core/*.c firmware_shim/core/*.h \
               firmware_shim/app/src/*.c firmware_shim/app/src/*.h firmware_shim/standin/*.h sim/csrc/*.c sim/csrc/*.h) \
             codegen/build_bindings.py sim/build_cloop.py sim/build_fw.py setup.py
BINDINGS  := $(VENV)/.bindings

.PHONY: all codegen test test-fast bench fuzz figures paper-experiment estimate-models firmware sil-firmware export \
        clean venv cflib-examples

all: codegen

# setuptools warns on every editable install that a folder named like the package may shadow it: here it is the
# package (flatquat/), so the warning says nothing; anything else it says is printed.
QUIET_EDITABLE := PYTHONWARNINGS="ignore:Editable installation"

$(STAMP): pyproject.toml setup.py
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q "setuptools==80.9.0" "cffi==2.1.1" wheel
	$(QUIET_EDITABLE) $(PY) -m pip install -q --no-build-isolation -e ".[dev]"
	touch $@

# Removing the built modules first makes the editable install recompile them (setuptools does not track headers).
$(BINDINGS): $(STAMP) $(C_SOURCES)
	rm -rf build/ext codegen/_fq_*.so sim/_cloop_*.so sim/_fw_*.so
	$(QUIET_EDITABLE) $(PY) -m pip install -q --no-build-isolation --no-deps -e .
	touch $@

venv: $(STAMP)

## codegen: derive with SymPy, convert to CasADi, write generated_c/ (deterministic), rebuild the bindings
codegen: $(STAMP)
	$(FQ) codegen --out generated_c
	$(MAKE) --no-print-directory $(BINDINGS)

# cflib's own example scripts, run unchanged against the simulated Crazyflie by tests/test_cflib_examples.py: the
# examples/ folder of the pinned cflib release's source distribution (PyPI; the pin is pyproject.toml's). Offline,
# `make test` goes on and those tests skip saying so (under FLATQUAT_REQUIRE_TOOLS=1 they fail).
CFLIB_PIN      := $(shell sed -n 's/^cflib = \["\(cflib==[^"]*\)"\]/\1/p' pyproject.toml)
CFLIB_EXAMPLES := build/cflib-examples/.stamp
$(CFLIB_EXAMPLES): pyproject.toml | $(STAMP)
	rm -rf build/cflib-examples build/cflib-sdist
	$(PY) -m pip download -q --no-deps --no-binary :all: -d build/cflib-sdist "$(CFLIB_PIN)"
	$(PY) -c "import sys, tarfile; from pathlib import Path; \
	  t = tarfile.open(next(Path('build/cflib-sdist').glob('cflib-*.tar.gz'))); \
	  t.extractall('build/cflib-examples', [m for m in t.getmembers() if '/examples/' in m.name], filter='data')"
	touch $@

cflib-examples: $(CFLIB_EXAMPLES)

## test: everything (symbolic proofs, generated C vs SymPy and NumPy, hygiene, drift, closed loop, QEMU, install)
test: $(BINDINGS)
	@$(MAKE) --no-print-directory $(CFLIB_EXAMPLES) || echo "make test: cflib's examples not downloaded (offline?)" >&2
	@$(PY) -m pytest -q; rc=$$?; \
	if [ $$rc -eq 5 ]; then echo "make test: pytest collected no tests" >&2; exit 1; fi; exit $$rc

## test-fast: the edit loop: everything but the tests marked slow (flights, campaigns, the install)
test-fast: $(BINDINGS)
	$(PY) -m pytest -q -m "not slow"

## bench: measured cost figures (printed; see bench/README.md)
bench: $(BINDINGS)
	$(FQ) bench

## figures: the paper's Fig. 2/3/5 redrawn from the closed loop with the C core, and docs/figures/results.md
figures: $(BINDINGS)
	$(FQ) figures --out docs/figures

## paper-experiment: the paper's experiment (Section 4.3) on Loco Positioning, Fig. 3 and Fig. 5 redrawn into
## docs/figures; SIL=build/sil-firmware puts the firmware's own filter in the loop (else: its fitted model)
paper-experiment: $(BINDINGS)
	$(PY) -m flatquat.studies.paper_experiment $(if $(SIL),--bindings $(SIL)) --out docs/figures

## estimate-models: refit vehicles/estimates/ (the filter's error per vehicle and positioning system), with the
## firmware's bindings: make estimate-models SIL=build/sil-firmware
ESTIMATE_SYSTEMS := mocap lighthouse lps-twr lps-tdoa flow
estimate-models: $(BINDINGS)
	@test -n "$(SIL)" || { echo "usage: make estimate-models SIL=build/sil-firmware (make sil-firmware first)" >&2; exit 1; }
	for v in $$($(PY) -c "from flatquat import vehicles; print(*vehicles.MODULES)"); do \
	  for s in $(ESTIMATE_SYSTEMS); do \
	    $(PY) -m flatquat.crazyflie.compare --bindings $(SIL) --vehicle $$v --positioning $$s \
	      --out vehicles/estimates/$$v-$$s.json || exit 1; \
	  done; \
	done

## firmware: Crazyflie firmware with this controller: make firmware CRAZYFLIE_BASE=<crazyflie-firmware checkout>
## [PLATFORM=cf21bl] (configures the tree's <PLATFORM>_defconfig first; without it the last configuration, cf2 at first)
firmware:
	$(if $(PLATFORM),$(MAKE) -C firmware_shim/app $(if $(CRAZYFLIE_BASE),CRAZYFLIE_BASE=$(abspath $(CRAZYFLIE_BASE))) \
	  $(PLATFORM)_defconfig)
	$(MAKE) -C firmware_shim/app $(if $(CRAZYFLIE_BASE),CRAZYFLIE_BASE=$(abspath $(CRAZYFLIE_BASE)))

## sil-firmware: the firmware's Python bindings (cffirmware, SWIG) from CRAZYFLIE_BASE with this app compiled in, into
## build/sil-firmware (for `flatquat compare --bindings build/sil-firmware`); nothing is written into the tree
sil-firmware: $(BINDINGS)
	@test -n "$(CRAZYFLIE_BASE)" || { echo "usage: make sil-firmware CRAZYFLIE_BASE=<crazyflie-firmware tree>" >&2; exit 1; }
	$(PY) -m flatquat.crazyflie.sil_firmware --base "$(abspath $(CRAZYFLIE_BASE))" --out build/sil-firmware

## export: the generated C and the controller core into DEST, for an in-tree firmware build
export:
	@test -n "$(DEST)" || { echo "usage: make export DEST=<folder>" >&2; exit 1; }
	mkdir -p "$(DEST)"
	cp generated_c/flatquat.h generated_c/fq_*.c firmware_shim/core/*.h firmware_shim/core/*.c "$(DEST)/"

## fuzz: the long ASan/UBSan campaign of the controller core and adapter (FUZZ_ITERATIONS, FUZZ_SEED)
fuzz: $(BINDINGS)
	FLATQUAT_FUZZ_ITERATIONS=$(or $(FUZZ_ITERATIONS),20000000) FLATQUAT_FUZZ_SEED=$(or $(FUZZ_SEED),$$(date +%s)) \
	$(PY) -m pytest -q tests/test_fuzz_core.py -k campaign

clean:
	rm -rf build *.egg-info .pytest_cache $(BINDINGS)
	find . -name __pycache__ -prune -exec rm -rf {} +
