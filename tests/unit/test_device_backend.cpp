// Backend selection (cpu, mpi, cuda) and the engine pieces under the one explicit stepper: device plans, field engines.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "horizon/core/deck.hpp"
#include "horizon/core/errors.hpp"
#include "horizon/core/output.hpp"
#include "horizon/diffusion/device_plan.hpp"
#include "horizon/engine/backend.hpp"
#include "horizon/registry/registry.hpp"
#include "support/device_cases.hpp"

using namespace horizon;
using namespace horizon::engine;
using namespace horizon::testing;

TEST(Backend, NamesAndParsing) {
  EXPECT_EQ(parse_backend("cpu"), Backend::cpu);
  EXPECT_EQ(parse_backend("mpi"), Backend::mpi);
  EXPECT_EQ(parse_backend("cuda"), Backend::cuda);
  EXPECT_THROW(parse_backend("gpu"), std::invalid_argument);
  EXPECT_TRUE(backend_compiled(Backend::cpu));
  EXPECT_EQ(backend_unavailable_reason(Backend::cpu), "");
  auto c = compiled_backends();
  EXPECT_EQ(c.front(), "cpu");
#ifdef HORIZON_WITH_CUDA
  EXPECT_TRUE(backend_compiled(Backend::cuda));
#else
  EXPECT_FALSE(backend_compiled(Backend::cuda));
  EXPECT_NE(backend_unavailable_reason(Backend::cuda).find("-DHORIZON_ENABLE_CUDA=ON"), std::string::npos);
  EXPECT_EQ(cuda_device_count(), 0);
#endif
}

namespace {
std::string deck_1d(const std::string& extra) {
  return R"(problem: diffusion
diffusivity: 0.2
horizon: 0.2
kernel: {type: conic, c: 12/delta^3}
domain:
  omega: {lo: [-1], hi: [1]}
boundary:
  x-: {type: dirichlet, value: -1}
  x+: {type: dirichlet, value: 1}
discretization: {cells: [96]}
time: {dt: 1.0e-2, t_final: 0.05}
initial: x + sin(pi*x)
output: {dir: /tmp/hz/unused, fields: false}
)" + extra;
}

// Runs the deck with the given --backend; returns "" or the error class and message.
std::string run_with(const std::string& text, const std::string& backend) {
  auto dir = std::filesystem::temp_directory_path() / ("horizon-backend-test-" + std::to_string(::getpid()));
  try {
    std::vector<std::string> ov{"output.dir=\"" + dir.string() + "\""};
    if (!backend.empty()) ov.push_back("backend=" + backend);
    auto deck = Deck::from_string(text, "<deck>", ov);
    auto p = registry::make_problem(deck);
    OutputDir out(p->output_dir(), true);
    RunOptions opt;
    opt.quiet = true;
    auto s = p->run(out, opt);
    std::filesystem::remove_all(dir);
    return "ok:" + s["backend"].dump().substr(1, s["backend"].dump().size() - 2);
  } catch (const InputError& e) {
    std::filesystem::remove_all(dir);
    return std::string("input:") + e.what();
  } catch (const RuntimeError& e) {
    std::filesystem::remove_all(dir);
    return std::string("runtime:") + e.what();
  }
}

// A run asked for backend cuda: with CUDA compiled in and a device, it runs on cuda; compiled in without a device, a
// runtime error (exit 1) naming it; not compiled in, an input error (exit 2) whose message contains `not_compiled`.
// Never a silent CPU run.
void expect_cuda_outcome(const std::string& e, const std::string& not_compiled) {
#ifdef HORIZON_WITH_CUDA
  (void)not_compiled;
  if (cuda_device_count() == 0) {
    EXPECT_EQ(e.rfind("runtime:", 0), 0u) << e;
    EXPECT_NE(e.find("no usable CUDA device"), std::string::npos) << e;
  } else {
    EXPECT_EQ(e, "ok:cuda");
  }
#else
  EXPECT_EQ(e.rfind("input:", 0), 0u) << e;
  EXPECT_NE(e.find(not_compiled), std::string::npos) << e;
#endif
}

// A small problem: mechanics deck (2D, a displacement and a traction face).
std::string mechanics_deck(const std::string& extra) {
  return R"(problem: mechanics
horizon: 0.15
material: {model: bond_based, E: 1.0, rho: 1.0}
domain:
  omega: {lo: [0, 0], hi: [1, 0.5]}
boundary:
  x-: {type: displacement, value: [0, 0]}
  x+: {type: traction, value: [0.01, 0]}
discretization: {cells: [28, 16], planner: estimate}
time: {integrator: verlet, t_final: 0.2}
output: {dir: /tmp/hz/unused, fields: false}
)" + extra;
}
}  // namespace

TEST(Backend, CpuIsTheDefaultAndExplicit) {
  EXPECT_EQ(run_with(deck_1d(""), ""), "ok:cpu");
  EXPECT_EQ(run_with(deck_1d(""), "cpu"), "ok:cpu");
  EXPECT_EQ(run_with(deck_1d("backend: cpu\n"), ""), "ok:cpu");
}

TEST(Backend, UnknownBackendIsAnInputError) {
  std::string e = run_with(deck_1d(""), "gpu");
  EXPECT_EQ(e.rfind("input:", 0), 0u) << e;
  EXPECT_NE(e.find("backend: expected one of auto | cpu | mpi | cuda, got 'gpu'"), std::string::npos) << e;
  std::string d = run_with(deck_1d("backend: gpu\n"), "");
  EXPECT_EQ(d.rfind("input:", 0), 0u) << d;
}

// Not compiled in: an input error (exit 2) naming the CMake option; compiled in but no device: a runtime
// error (exit 1). Never a silent CPU run.
TEST(Backend, CudaWithoutCudaOrWithoutDeviceIsAnError) {
  for (const std::string& how : {std::string("cli"), std::string("deck")}) {
    std::string e = how == "cli" ? run_with(deck_1d(""), "cuda") : run_with(deck_1d("backend: cuda\n"), "");
    expect_cuda_outcome(e, "not compiled into this horizon");
  }
}

// The same for problem: mechanics (its transforms on cuFFT), double and float; the reason names the CMake option.
TEST(Backend, MechanicsCpuRunsAndCudaIsAnErrorWithoutCudaOrWithoutADevice) {
  EXPECT_EQ(run_with(mechanics_deck(""), "cpu"), "ok:cpu");
  for (const std::string& precision : {std::string("double"), std::string("float")}) {
    const std::string e = run_with(mechanics_deck("backend: cuda\nprecision: " + precision + "\n"), "");
    expect_cuda_outcome(e, "backend: backend cuda: backend 'cuda' is not compiled into this horizon");
#ifndef HORIZON_WITH_CUDA
    EXPECT_NE(e.find("HORIZON_ENABLE_CUDA"), std::string::npos) << e;
#endif
  }
}

TEST(Backend, DeviceUnsupportedConfigurationsAreNamed) {
  EXPECT_EQ(device_unsupported_reason(false, std::nullopt), "");
  EXPECT_NE(device_unsupported_reason(true, std::nullopt).find("direct"), std::string::npos);
  NonlinearSpec ok{node_expr("u"), node_expr("2*delta")};
  EXPECT_EQ(device_unsupported_reason(false, ok), "");
  NonlinearSpec bad{node_expr("1 + u^2"), node_expr("u")};
  EXPECT_NE(device_unsupported_reason(false, bad).find("1 + u^2"), std::string::npos);
  EXPECT_NE(device_unsupported_reason(false, std::nullopt, "steady").find("steady"), std::string::npos);
}

// The packed maps of the plan (what is uploaded once) reproduce Constraints::apply exactly, for face
// conditions with interpolation (1D), the volume constraint (2D) and edges/corners/cutouts with nearest (3D).
TEST(DevicePlan, PackedConstraintMapsReproduceConstraintsApply) {
  for (const DeviceCase& c : {case_1d("euler", ConstraintMethod::ec), case_2d(true, "euler"), case_3d("euler", 22)}) {
    const Grid& g = c.spec.grid;
    DiffusionSystem sys(c.spec, make_serial_decomposition(g), 1);
    Constraints& cons = sys.constraints();
    const Domain& d = sys.domain();
    cons.set_time(0.3);
    DevicePlan p = make_device_plan(sys, false, false, c.spec.time.dt);
    ASSERT_FALSE(p.gamma.empty()) << c.name;
    ASSERT_EQ(p.ptr.size(), p.gamma.size() + 1) << c.name;
    ASSERT_EQ(p.idx.size(), p.w.size()) << c.name;
    std::vector<double> a(std::size_t(g.padded_size())), b;
    for (std::size_t n = 0; n < a.size(); ++n) a[n] = std::sin(0.37 * double(n)) + 0.1 * double(n % 7);
    b = a;
    cons.apply(a.data());
    for (std::size_t k = 0; k < p.gamma.size(); ++k) {
      double v = cons.offsets()[k];
      for (std::int64_t q = p.ptr[k]; q < p.ptr[k + 1]; ++q) v += p.w[std::size_t(q)] * b[std::size_t(p.idx[std::size_t(q)])];
      b[std::size_t(p.gamma[k])] = v;
    }
    for (std::int64_t n : p.gap) b[std::size_t(n)] = 0.0;
    EXPECT_EQ(a, b) << c.name;
    EXPECT_EQ(p.omega, d.omega);
    EXPECT_EQ(p.symbol.size(), std::size_t(g.spectral_size()));
    EXPECT_GT(p.field_bytes(), std::size_t(3 * g.padded_size() * 8));
  }
}

// One algorithm, two kernels: the explicit stepper over the host field engine equals the fused FFT steps to
// round-off where both exist (Euler/RK4, EC/VP, double), and works where only it does (nonlinear operator).
TEST(ExplicitStepper, GenericEqualsFused) {
  std::vector<DeviceCase> cases = {case_1d("euler", ConstraintMethod::ec),  // source(t), data(t)
                                   case_1d("rk4", ConstraintMethod::ec),
                                   case_1d("euler", ConstraintMethod::vp),
                                   case_1d("rk4", ConstraintMethod::vp),
                                   case_3d("euler", 22),
                                   case_3d("rk4", 22)};
  for (auto& c : cases) {
    c.steps = c.spec.grid.dim == 3 ? 8 : 30;
    auto fused = run_case(c, "fused");
    auto generic = run_case(c, "generic");
    EXPECT_LE(relative_difference(fused, generic), 1e-12) << c.name << " " << c.spec.time.integrator;
    auto c0 = c;  // and something happened
    c0.steps = 0;
    EXPECT_GT(relative_difference(fused, run_case(c0)), 1e-6) << c.name;
  }
  for (auto c : {case_2d(true, "euler"), case_2d(false, "rk4")}) {  // eqs. 61, 34: the generic path only
    c.steps = 20;
    auto c0 = c;
    c0.steps = 0;
    EXPECT_GT(relative_difference(run_case(c, "generic"), run_case(c0, "generic")), 1e-6) << c.name;
  }
}
