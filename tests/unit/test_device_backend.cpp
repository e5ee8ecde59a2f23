// Unit tests of the device backend's host side: backend names/errors, plan packing, and the device algorithm on the host engine.
#include <gtest/gtest.h>

#include <filesystem>

#include "horizon/core/deck.hpp"
#include "horizon/core/errors.hpp"
#include "horizon/core/output.hpp"
#include "horizon/core/problem.hpp"
#include "horizon/diffusion/backend.hpp"
#include "support/device_cases.hpp"

using namespace horizon;
using namespace horizon::testing;

TEST(Backend, NamesAndParsing) {
  EXPECT_EQ(parse_backend("cpu"), Backend::cpu);
  EXPECT_EQ(parse_backend("mpi"), Backend::mpi);
  EXPECT_EQ(parse_backend("cuda"), Backend::cuda);
  EXPECT_THROW(parse_backend("gpu"), InputError);
  EXPECT_TRUE(backend_compiled(Backend::cpu));
  EXPECT_EQ(backend_unavailable_reason(Backend::cpu), "");
  auto c = compiled_backends();
  EXPECT_EQ(c.front(), "cpu");
#ifdef HORIZON_HAVE_CUDA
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
    auto deck = Deck::from_string(text, "<deck>", {"output.dir=\"" + dir.string() + "\""});
    auto p = make_problem(deck);
    OutputDir out(p->output_dir(), true);
    RunOptions opt;
    opt.quiet = true;
    opt.backend = backend;
    auto s = p->run(out, opt);
    std::filesystem::remove_all(dir);
    return "ok:" + s["backend"].get<std::string>();
  } catch (const InputError& e) {
    std::filesystem::remove_all(dir);
    return std::string("input:") + e.what();
  } catch (const RuntimeError& e) {
    std::filesystem::remove_all(dir);
    return std::string("runtime:") + e.what();
  }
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
  EXPECT_NE(e.find("unknown"), std::string::npos) << e;
  std::string d = run_with(deck_1d("backend: gpu\n"), "");
  EXPECT_EQ(d.rfind("input:", 0), 0u) << d;
}

// Not compiled in: an input error (exit 2) naming the CMake option; compiled in but no device: a runtime
// error (exit 1). Never a silent CPU run.
TEST(Backend, CudaWithoutCudaOrWithoutDeviceIsAnError) {
  for (const std::string& how : {std::string("cli"), std::string("deck")}) {
    std::string e = how == "cli" ? run_with(deck_1d(""), "cuda") : run_with(deck_1d("backend: cuda\n"), "");
#ifdef HORIZON_HAVE_CUDA
    if (cuda_device_count() == 0) {
      EXPECT_EQ(e.rfind("runtime:", 0), 0u) << e;
      EXPECT_NE(e.find("no usable CUDA device"), std::string::npos) << e;
    } else {
      EXPECT_EQ(e, "ok:cuda");
    }
#else
    EXPECT_EQ(e.rfind("input:", 0), 0u) << e;
    EXPECT_NE(e.find("not compiled into this horizon"), std::string::npos) << e;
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
  for (const DeviceCase& c : {case_1d(Integrator::euler, ConstraintMethod::ec), case_2d(true, Integrator::euler),
                              case_3d(Integrator::euler, 22)}) {
    const Grid& g = c.g;
    Domain d = build_domain(g, c.ds, c.delta, 1);
    Constraints cons(g, c.ds, d, c.bs, c.delta, c.nu, 1);
    cons.set_time(0.3);
    DevicePlan p = make_device_plan(g, c.kernel(), c.nu, d, cons, c.nl, false, c.cfg);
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

// The device algorithm (DeviceStepper over the host reference engine) gives the CPU steppers' fields.
TEST(DeviceStepperHost, MatchesCpuSteppers) {
  std::vector<DeviceCase> cases = {case_1d(Integrator::euler, ConstraintMethod::ec),  // fused path, source(t), data(t)
                                   case_1d(Integrator::rk4, ConstraintMethod::ec),
                                   case_1d(Integrator::euler, ConstraintMethod::vp),
                                   case_1d(Integrator::rk4, ConstraintMethod::vp),
                                   case_2d(true, Integrator::euler),                   // eq. 61
                                   case_2d(false, Integrator::rk4),                    // eq. 34
                                   case_3d(Integrator::euler, 22),
                                   case_3d(Integrator::rk4, 22)};
  for (auto& c : cases) {
    c.steps = c.g.dim == 3 ? 8 : 30;
    auto cpu = run_case(c);
    auto dev = run_case(c, "host");
    EXPECT_LE(relative_difference(cpu, dev), 1e-13) << c.name << " " << (c.cfg.integrator == Integrator::rk4 ? "rk4" : "euler");
    // and something happened
    auto c0 = c;
    c0.steps = 0;
    EXPECT_GT(relative_difference(cpu, run_case(c0)), 1e-6) << c.name;
  }
}

TEST(DeviceStepperHost, ReductionsAndGather) {
  DeviceCase c = case_3d(Integrator::euler, 22);
  Domain d = build_domain(c.g, c.ds, c.delta, 1);
  Constraints cons(c.g, c.ds, d, c.bs, c.delta, c.nu, 1);
  auto st = make_device_stepper("host", c.g, c.kernel(), c.nu, d, cons, nullptr, std::nullopt, c.cfg);
  AlignedBuffer u(c.g.padded_size());
  for (std::size_t q = 0; q < d.omega.size(); ++q) u[d.omega[q]] = 0.25 + 0.001 * double(q % 13);
  st->initialize(u.data(), 0.0);
  double mean = 0;
  for (std::int64_t n : d.omega) mean += u[n];
  mean /= double(d.omega.size());
  EXPECT_NEAR(st->omega_mean(), mean, 1e-14);
  std::vector<double> exact(std::size_t(c.g.padded_size()), 0.25);
  double e = 0;
  for (std::int64_t n : d.omega) e = std::max(e, std::abs(u[n] - 0.25));
  EXPECT_DOUBLE_EQ(st->max_abs_error(exact.data()), e);
  ASSERT_FALSE(d.gamma.empty());
  std::vector<std::int64_t> nodes = {d.omega.front(), d.gamma.front(), d.omega.back()};
  auto v = st->gather(nodes);
  EXPECT_EQ(v, (std::vector<double>{u[nodes[0]], u[nodes[1]], u[nodes[2]]}));
}
