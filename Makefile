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
  libfftw3-dev libhdf5-dev liblapack-dev libgtest-dev libgmock-dev libbenchmark-dev libcgal-dev libpng-dev \
  python3 python3-matplotlib python3-numpy \
  pybind11-dev python3-dev python3-pytest python3-scipy jupyter-nbconvert python3-ipykernel
DEB_PACKAGES_MPI := libopenmpi-dev openmpi-bin libfftw3-mpi-dev libhdf5-openmpi-dev
# The libFuzzer build (`fuzz` preset): clang, its sanitizer/fuzzer runtimes, and the OpenMP runtime clang links.
DEB_PACKAGES_FUZZ := clang libclang-rt-14-dev libomp-dev
# The ParaView check of the 1D/2D/3D XDMF output (tests/cli/paraview_xdmf.sh, tools/paraview_check.py): pvpython, Xvfb.
DEB_PACKAGES_VIS := paraview xvfb

.PHONY: all deps deps-mpi deps-fuzz deps-vis build demo test test-all bench bench-corrosion bench-mechanics bench-python \
  bench-time-to-solution clean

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

deps-fuzz:
	@$(MAKE) --no-print-directory deps DEB_PACKAGES="$(DEB_PACKAGES_FUZZ)"

deps-vis:
	@$(MAKE) --no-print-directory deps DEB_PACKAGES="$(DEB_PACKAGES_VIS)"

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
	@if compgen -G "$(BUILD_DIR)/python/horizon/_horizon*.so" >/dev/null; then \
	  PYTHONPATH=$(BUILD_DIR)/python MPLBACKEND=Agg $(PYTHON) examples/python/bar_delta_convergence.py --out $(DEMO_OUT)/python; \
	else echo "demo: the Python module was not built (pybind11-dev, python3-dev): skipped examples/python"; fi
	@echo "demo: results and pictures in $(DEMO_OUT)/"

# The default suite: unit, regression, convergence, CLI and python (pytest, examples/python, the notebook) tests
# (labels fuzz/mpi/gpu run elsewhere).
test: build
	OMP_WAIT_POLICY=passive ctest --test-dir $(BUILD_DIR) --output-on-failure -j$(JOBS) -LE "fuzz|mpi|gpu|slow"

test-all: build
	OMP_WAIT_POLICY=passive ctest --test-dir $(BUILD_DIR) --output-on-failure -j$(JOBS)

# Micro (Google Benchmark) and macro (`horizon bench`, the 3D cube run) benchmarks, then bench-mechanics and
# bench-time-to-solution (about 5 minutes of its own at the VM's usual speed; REPEAT=3 keeps the fastest of 3
# interleaved runs per row). Everything lands in $(BENCH_OUT)/, and $(BENCH_OUT)/benchmarks.md is ready to paste into
# docs/benchmarks.md. FULL=1 also runs the cube to t = 1 (18,182
# steps) in double and float, and the mechanics example at the authors' grid.
BENCH_OUT ?= out/bench
bench: deps
	cmake --preset $(PRESET) -DHORIZON_BUILD_BENCH=ON >/dev/null
	cmake --build $(BUILD_DIR) -j$(JOBS)
	@mkdir -p $(BENCH_OUT)
	@if [ -x $(BUILD_DIR)/bench/horizon_bench ]; then OMP_WAIT_POLICY=passive $(BUILD_DIR)/bench/horizon_bench \
	  --benchmark_min_time=0.2 --benchmark_out=$(BENCH_OUT)/micro.json --benchmark_out_format=json; fi
	for p in double float; do for t in 1 2; do \
	  $(HORIZON) bench step --dim 3 --cells 128 --threads $$t --precision $$p --json $(BENCH_OUT)/step_128_$${p}_t$$t.json >/dev/null || exit 1; \
	done; done
	$(HORIZON) bench direct --dim 3 --cells 64 --threads 2 --repeats 3 --json $(BENCH_OUT)/direct_064.json >/dev/null
	$(HORIZON) bench direct --dim 3 --cells 128 --threads 2 --repeats 3 --json $(BENCH_OUT)/direct_128.json >/dev/null
	$(HORIZON) bench scaling --dim 1 --threads 1 --repeats 3 --csv $(BENCH_OUT)/scaling_1d.csv --json $(BENCH_OUT)/scaling_1d.json >/dev/null
	-$(PYTHON) tools/plot_scaling.py $(BENCH_OUT)/scaling_1d.csv $(BENCH_OUT)/scaling_1d.png
	for p in double float; do \
	  /usr/bin/time -v -o $(BENCH_OUT)/cube_128_$${p}_t0.1.time $(HORIZON) run examples/diffusion-3d-cube-cutout/deck.yaml \
	    'discretization.cells=[128,128,128]' time.dt=5.5e-5 time.t_final=0.1 output.every=0 output.fields=false output.slices=false reference=null precision=$$p \
	    --out $(BENCH_OUT)/cube_128_$${p}_t0.1 --force --quiet || exit 1; \
	  if [ "$(FULL)" = 1 ]; then /usr/bin/time -v -o $(BENCH_OUT)/cube_128_$${p}_t1.time $(HORIZON) run \
	    examples/diffusion-3d-cube-cutout/deck.yaml 'discretization.cells=[128,128,128]' time.dt=5.5e-5 time.t_final=1 \
	    output.every=0 output.fields=false output.slices=false reference=null precision=$$p --out $(BENCH_OUT)/cube_128_$${p}_t1 --force --quiet || exit 1; fi; \
	done
	@if compgen -G "$(BUILD_DIR)/python/horizon/_horizon*.so" >/dev/null; then \
	  OMP_WAIT_POLICY=passive HORIZON_FFTW_WISDOM=off PYTHONPATH=$(BUILD_DIR)/python $(PYTHON) bench/python/bench_python.py \
	    --horizon $(HORIZON) --out $(BENCH_OUT) >/dev/null || exit 1; fi
	$(PYTHON) tools/bench_report.py $(BENCH_OUT) >/dev/null
	$(MAKE) --no-print-directory bench-mechanics
	$(MAKE) --no-print-directory bench-time-to-solution
	@echo "bench: results in $(BENCH_OUT)/ (markdown: $(BENCH_OUT)/benchmarks.md)"

# The corrosion step against the raw FFT pairs of its grid, side by side (docs/benchmarks.md, issue 15), with 1 and 2
# threads; FULL=1 also times the three examples at full size (the uniform copper run, 654 steps; the diffusion-controlled
# copper run to 300 s with RKL2; the pitting run to 40 s). Results and the load average in $(BENCH_OUT)/corrosion_*.
bench-corrosion: deps
	cmake --preset $(PRESET) -DHORIZON_BUILD_BENCH=ON >/dev/null
	cmake --build $(BUILD_DIR) -j$(JOBS) --target horizon horizon_corrosion_bench
	@mkdir -p $(BENCH_OUT)
	for t in 1 2; do OMP_WAIT_POLICY=passive $(BUILD_DIR)/bench/horizon_corrosion_bench --threads $$t --repeats 9 --steps 3 \
	  --json $(BENCH_OUT)/corrosion_step_t$$t.json | tee $(BENCH_OUT)/corrosion_step_t$$t.txt || exit 1; done
	@if [ "$(FULL)" = 1 ]; then for e in uniform-copper diffusion-controlled pitting-steel; do \
	  /usr/bin/time -v -o $(BENCH_OUT)/corrosion_$$e.time $(HORIZON) run examples/corrosion-$$e/deck.yaml --threads 1 \
	    output.fields=false --out $(BENCH_OUT)/corrosion-$$e --force --quiet || exit 1; \
	  $(PYTHON) -c "import json,sys; s=json.load(open('$(BENCH_OUT)/corrosion-'+sys.argv[1]+'/summary.json')); \
	    print(sys.argv[1], s['steps'], 'steps', round(s['wall_seconds'], 1), 's', s['solver'])" $$e; done; fi
	@echo "bench-corrosion: results in $(BENCH_OUT)/corrosion_*"
# Issue 17: the 3D cube at 128^3 to t = 1, adaptive BDF2/RKL2 in double and float with 1 and 2 threads against
# forward Euler, FFT pairs, wall time and accuracy; table.md and work_precision.png (docs/benchmarks.md). About 4
# minutes (plus 1 for the cached reference); BASE=binary adds an older build side by side.
bench-time-to-solution: build
	BASE=$(BASE) tools/bench_time_to_solution.sh $(HORIZON) $(BENCH_OUT)/time-to-solution

# Mechanics: the glass-branching step (demo grid; FULL=1 also the authors' 510 x 210 x 20 grid and its 660-step run),
# 1 and 2 threads, with and without fracture: s/step against the seconds of its FFTs (docs/benchmarks.md).
bench-mechanics: build
	FULL=$(FULL) tools/bench_mechanics.sh $(HORIZON) $(BENCH_OUT)/mechanics

# The Python API's overhead alone (a 64^3 run stepped from Python vs the CLI; sim.operator vs the C++ apply).
bench-python: build
	OMP_WAIT_POLICY=passive HORIZON_FFTW_WISDOM=off PYTHONPATH=$(BUILD_DIR)/python $(PYTHON) bench/python/bench_python.py \
	  --horizon $(HORIZON) --out $(BENCH_OUT)

clean:
	rm -rf build out
