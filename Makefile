# Horizon: one entry point for newcomers. `make demo` and `make test` work on a fresh Debian 12 machine.
SHELL := /bin/bash
PRESET ?= default
BUILD_DIR := build/$(PRESET)
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
PYTHON := /usr/bin/python3
HORIZON := $(BUILD_DIR)/horizon
DEMO_OUT ?= out/demo

# Debian packages the CPU build, tests and plots need (MPI/CUDA extras: see README).
DEB_PACKAGES := cmake g++ make pkg-config git \
  libyaml-cpp-dev libmuparser-dev libcli11-dev libfmt-dev libeigen3-dev nlohmann-json3-dev \
  libfftw3-dev libhdf5-dev liblapack-dev libgtest-dev libgmock-dev libbenchmark-dev \
  python3 python3-matplotlib python3-numpy
DEB_PACKAGES_MPI := libopenmpi-dev openmpi-bin libfftw3-mpi-dev libhdf5-openmpi-dev

.PHONY: all deps deps-mpi build demo test test-all bench clean

all: build

deps:
	@missing=$$(for p in $(DEB_PACKAGES); do dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q "install ok installed" || echo $$p; done); \
	if [ -z "$$missing" ]; then echo "deps: all Debian packages present"; exit 0; fi; \
	echo "deps: installing missing Debian packages:" $$missing; \
	if [ "$$(id -u)" = 0 ]; then \
	  DEBIAN_FRONTEND=noninteractive apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing; \
	elif command -v sudo >/dev/null && sudo -n true 2>/dev/null; then \
	  sudo DEBIAN_FRONTEND=noninteractive apt-get update -qq && sudo DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing; \
	else \
	  echo "deps: not root; run this, then make again:"; \
	  echo "  sudo apt-get update && sudo apt-get install -y $$missing"; exit 1; \
	fi

deps-mpi:
	@$(MAKE) --no-print-directory deps DEB_PACKAGES="$(DEB_PACKAGES_MPI)"

build: deps
	cmake --preset $(PRESET) >/dev/null
	cmake --build $(BUILD_DIR) -j$(JOBS)

# The main job on a small default: the quartic delta-convergence study of Prudhomme & Diehl (Table 3)
# with its pictures, then the FCBM 3D cube at demo resolution when the diffusion engine is built in.
demo: build
	$(HORIZON) run examples/bar-quartic-delta-convergence/deck.yaml --out $(DEMO_OUT)/bar-quartic-delta-convergence --force
	$(PYTHON) tools/plot_bar.py $(DEMO_OUT)/bar-quartic-delta-convergence
	@if $(HORIZON) list | grep -q diffusion && [ -f examples/diffusion-3d-cube-cutout/deck.yaml ]; then \
	  $(HORIZON) run examples/diffusion-3d-cube-cutout/deck.yaml --out $(DEMO_OUT)/diffusion-3d-cube-cutout --force && \
	  $(PYTHON) tools/plot_diffusion.py $(DEMO_OUT)/diffusion-3d-cube-cutout; fi
	@echo "demo: results and pictures in $(DEMO_OUT)/"

# The default suite: unit, regression, convergence and CLI tests (labels fuzz/mpi/gpu run elsewhere).
test: build
	OMP_WAIT_POLICY=passive ctest --test-dir $(BUILD_DIR) --output-on-failure -j$(JOBS) -LE "fuzz|mpi|gpu|slow"

test-all: build
	OMP_WAIT_POLICY=passive ctest --test-dir $(BUILD_DIR) --output-on-failure -j$(JOBS)

bench: deps
	cmake --preset $(PRESET) -DHORIZON_BUILD_BENCH=ON >/dev/null
	cmake --build $(BUILD_DIR) -j$(JOBS)
	@if [ -x $(BUILD_DIR)/bench/horizon_bench ]; then $(BUILD_DIR)/bench/horizon_bench; fi

clean:
	rm -rf build out
