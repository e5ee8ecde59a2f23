// Google Benchmark micro-benchmarks of the FCBM operator pieces: FFT pair, spectral pass, fused steps, direct operator, constraints.
#include <benchmark/benchmark.h>

#include <chrono>
#include <memory>
#include <string>

#include "horizon/core/deck.hpp"
#include "horizon/diffusion/box_lift.hpp"
#include "horizon/diffusion/ec_system.hpp"
#include "horizon/diffusion/operator.hpp"
#include "horizon/diffusion/rkl2.hpp"
#include "horizon/diffusion/spec.hpp"
#include "horizon/diffusion/stepper.hpp"
#include "horizon/diffusion/system.hpp"
#include "horizon/engine/constraints.hpp"
#include "horizon/engine/decomposition.hpp"
#include "horizon/engine/domain.hpp"

using namespace horizon::diffusion;
using horizon::Grid;

namespace {

Grid cube(std::int64_t n) {
  Grid g;
  g.dim = 3;
  for (int a = 0; a < 3; ++a) {
    g.cells[a] = n;
    g.lo[a] = -1.1;
    g.spacing[a] = 2.2 / double(n);
  }
  return g;
}

// The paper's cube (Section 5.3) without the cutout, volume constraint 0: the constraint pass at its real size.
struct Cube {
  Grid g;
  DomainSpec ds;
  Kernel k{KernelType::inverse_square, 0.1};
  Domain d;
  std::unique_ptr<Constraints> c;
  explicit Cube(std::int64_t n, int threads) : g(cube(n)) {
    for (int a = 0; a < 3; ++a) ds.omega_lo[a] = -1, ds.omega_hi[a] = 1;
    BoundarySpec bs;
    bs.volume = horizon::Expression("0", node_variables());
    d = build_domain(g, ds, 0.1, threads);
    c = std::make_unique<Constraints>(g, ds, d, bs, 0.1, 10.0, threads);
  }
};

template <class T>
void BM_FftPair(benchmark::State& st) {
  Grid g = cube(st.range(0));
  const int th = int(st.range(1));
  BasicAlignedBuffer<T> b(g.padded_size());
  BasicFftPair<T> p(g, b.data(), th, Planner::measure);
  for (auto _ : st) {
    p.forward();
    p.backward();
    benchmark::DoNotOptimize(b.data());
  }
  st.SetItemsProcessed(st.iterations() * g.nodes());
}

void BM_SpectralMultiply(benchmark::State& st) {
  Grid g = cube(st.range(0));
  AlignedBuffer b(g.padded_size());
  std::vector<double> m(std::size_t(g.spectral_size()), 0.999);
  for (auto _ : st) {
    for (std::int64_t q = 0; q < g.spectral_size(); ++q) {
      b[2 * q] *= m[std::size_t(q)];
      b[2 * q + 1] *= m[std::size_t(q)];
    }
    benchmark::ClobberMemory();
  }
  st.SetBytesProcessed(st.iterations() * g.spectral_size() * 40);  // 16 B read + 16 B written + 8 B symbol
}

void BM_ConstraintsApply(benchmark::State& st) {
  Cube c(st.range(0), int(st.range(1)));
  AlignedBuffer u(c.g.padded_size());
  c.c->set_time(0);
  for (auto _ : st) {
    c.c->apply(u.data());
    benchmark::ClobberMemory();
  }
  st.counters["gamma"] = double(c.c->gamma_size());
}

// The fused step through the one stepper factory (a spec built in code; the system holds domain and constraints).
void BM_FusedStep(benchmark::State& st) {
  DiffusionSpec spec;
  spec.grid = cube(st.range(0));
  for (int a = 0; a < 3; ++a) spec.domain.omega_lo[a] = -1, spec.domain.omega_hi[a] = 1;
  spec.delta = 0.1;
  spec.nu = 10.0;
  spec.kernel = Kernel(KernelType::inverse_square, 0.1);
  spec.boundary.volume = horizon::Expression("0", node_variables());
  spec.precision = st.range(2) ? Precision::f32 : Precision::f64;
  spec.time.integrator = st.range(3) ? "rk4" : "euler";
  spec.threads = int(st.range(1));
  complete(spec);
  spec.time.dt = st.range(3) ? 5e-5 : 5.5e-5;
  DiffusionSystem sys(spec, horizon::engine::make_serial_decomposition(spec.grid), spec.threads);
  IntegratorConfig cfg = integrator_config(spec);
  auto s = make_stepper(sys, cfg);
  AlignedBuffer u(spec.grid.padded_size());
  s->start(u.data(), 0);
  double t = 0;
  for (auto _ : st) {
    double dt = cfg.dt;
    s->step(u.data(), t, dt);
  }
  st.SetItemsProcessed(st.iterations() * spec.grid.nodes());
}

void BM_DirectApply(benchmark::State& st) {
  Grid g = cube(st.range(0));
  Kernel k(KernelType::inverse_square, 0.1);
  auto op = make_direct_operator(g, k, 10.0, std::nullopt, int(st.range(1)));
  AlignedBuffer u(g.padded_size()), lu(g.padded_size());
  for (auto _ : st) op->apply(u.data(), lu.data(), 0);
  st.SetItemsProcessed(st.iterations() * g.nodes());
}

void BM_FftOperatorApply(benchmark::State& st) {
  Grid g = cube(st.range(0));
  Kernel k(KernelType::inverse_square, 0.1);
  auto op = make_fft_operator(g, k, 10.0, std::nullopt, int(st.range(1)), Planner::measure);
  AlignedBuffer u(g.padded_size()), lu(g.padded_size());
  for (auto _ : st) op->apply(u.data(), lu.data(), 0);
  st.SetItemsProcessed(st.iterations() * g.nodes());
}

// The paper's 3D run (examples/diffusion-3d-cube-cutout at n^3) as issue 17's lifted BDF2 runs it, float
// transforms: the lifted EC system and its state x = v of a smooth field (u = 1/2 + z/2 minus W at t).
struct LiftedCube {
  horizon::Deck deck;
  DiffusionSpec spec;
  DiffusionSystem sys;
  EcSystem ec;
  BoxLift lift;
  std::vector<double> x;
  LiftedCube(std::int64_t cells, std::int64_t threads, double t)
      : deck(load(cells, threads)), spec(read_spec(deck.root())),
        sys(spec, horizon::engine::make_serial_decomposition(spec.grid), spec.threads), ec(sys),
        lift(spec, sys.domain().omega), x(ec.size()) {
    ec.set_lift(&lift);
    for (std::size_t q = 0; q < x.size(); ++q) {
      const std::int64_t p = sys.domain().omega[q];
      x[q] = 0.5 + 0.5 * sys.local().coord(2, p / sys.local().padded_x() / sys.local().cells[1]);
    }
    ec.unlift(t, x.data());
  }
  static horizon::Deck load(std::int64_t cells, std::int64_t threads) {
    const std::string n = std::to_string(cells);
    return horizon::Deck::load(
        HORIZON_SOURCE_DIR "/examples/diffusion-3d-cube-cutout/deck.yaml",
        {"discretization.cells=[" + n + "," + n + "," + n + "]", "reference=null", "precision=float",
         "time.integrator=bdf2", "time.dt=0.05", "time.rtol=5e-3", "time.atol=5e-5", "time.lift=box",
         "threads=" + std::to_string(threads)});
  }
};

// One EC right-hand side evaluation (constraints + operator apply) of the lifted cube with `precision: float`
// transforms and with double ones, timed alternately inside each iteration so that both see the same machine.
void BM_EcApplyFloatVsDouble(benchmark::State& st) {
  LiftedCube c(st.range(0), st.range(1), 0.05);
  std::vector<double> f(c.ec.size());
  double tf = 0, td = 0;
  using clock = std::chrono::steady_clock;
  for (auto _ : st) {
    const auto t0 = clock::now();
    c.ec.rhs(c.x.data(), 0.05, f.data(), false);
    const auto t1 = clock::now();
    c.ec.rhs(c.x.data(), 0.05, f.data(), true);
    const auto t2 = clock::now();
    tf += std::chrono::duration<double>(t1 - t0).count();
    td += std::chrono::duration<double>(t2 - t1).count();
    benchmark::DoNotOptimize(f.data());
  }
  st.counters["float_ms"] = 1e3 * tf / double(st.iterations());
  st.counters["double_ms"] = 1e3 * td / double(st.iterations());
  st.counters["double_over_float"] = td / tf;
}

// One float RKL2 step of the lifted cube (h = 5e-3, 14 stages: the explicit start of issue 17's BDF2 runs) with the
// stages in the increment form (d_j = Y_j - Y_0 in float, Rkl2Step::set_increment_form) and carrying Y_j in double,
// alternately inside each iteration.
void BM_Rkl2StepIncrementsVsStates(benchmark::State& st) {
  const double t = 0.05, h = 5e-3;
  LiftedCube c(st.range(0), st.range(1), t);
  std::vector<double> f0(c.ec.size()), y(c.ec.size()), f1(c.ec.size());
  c.ec.rhs(c.x.data(), t, f0.data(), false);
  Rkl2Step rk(c.ec, c.spec.time.rate, c.spec.time.safety);
  const int s = rk.stages(h);
  double ti = 0, tp = 0;
  using clock = std::chrono::steady_clock;
  for (auto _ : st) {
    for (bool inc : {true, false}) {
      rk.set_increment_form(inc);
      const auto t0 = clock::now();
      rk.take(c.x.data(), f0.data(), t, h, s, y.data());
      rk.rhs_of_last(t + h, f1.data());
      (inc ? ti : tp) += std::chrono::duration<double>(clock::now() - t0).count();
      benchmark::DoNotOptimize(f1.data());
    }
  }
  st.counters["stages"] = s;
  st.counters["increments_ms"] = 1e3 * ti / double(st.iterations());
  st.counters["states_ms"] = 1e3 * tp / double(st.iterations());
  st.counters["states_over_increments"] = tp / ti;
}

}  // namespace

// Arguments: cells per axis, threads [, float?, rk4?]. Sizes keep `make bench` short.
BENCHMARK(BM_FftPair<double>)->Args({64, 1})->Args({128, 1})->Args({128, 2})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FftPair<float>)->Args({128, 1})->Args({128, 2})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SpectralMultiply)->Arg(128)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ConstraintsApply)->Args({128, 1})->Args({128, 2})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FusedStep)->Args({128, 1, 0, 0})->Args({128, 2, 0, 0})->Args({128, 1, 1, 0})->Args({128, 2, 1, 0})
    ->Args({64, 1, 0, 1})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FftOperatorApply)->Args({64, 1})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_EcApplyFloatVsDouble)->Args({128, 1})->Args({128, 2})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Rkl2StepIncrementsVsStates)->Args({128, 1})->Args({128, 2})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DirectApply)->Args({32, 1})->Args({64, 1})->Args({64, 2})->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
