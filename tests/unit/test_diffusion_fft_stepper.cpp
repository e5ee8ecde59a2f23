// Unit tests of the fused FFT steppers: = the generic stepper to round-off (double), float within its documented tolerance.
#include <gtest/gtest.h>

#include <cmath>

#include "horizon/diffusion/constraints.hpp"
#include "horizon/diffusion/domain.hpp"
#include "horizon/diffusion/fft_stepper.hpp"
#include "horizon/diffusion/operator.hpp"
#include "horizon/diffusion/stepper.hpp"

using namespace horizon::diffusion;
using horizon::Expression;

namespace {

// 2D: Omega [-1,1]^2 in the box grown by delta, a square cutout with a volume constraint g(x, y, t) on all of
// Gamma, and a source: every code path of the steppers (Omega, Gamma, Lambda, time-dependent data).
struct Case {
  Grid g;
  DomainSpec ds;
  double delta = 0.3, nu = 0.7;
  Kernel k{KernelType::conic, 0.3, 0.2};
  Domain d;
  std::unique_ptr<Constraints> c;
  std::unique_ptr<NodeFunction> src;
  Case() {
    g.dim = 2;
    for (int a = 0; a < 2; ++a) {
      ds.omega_lo[a] = -1;
      ds.omega_hi[a] = 1;
      g.cells[a] = 40 + 2 * a;
      g.lo[a] = -1.5;
      g.spacing[a] = 3.0 / double(g.cells[a]);  // box [-1.5, 1.5]: Lambda is not empty
    }
    BoundarySpec bs;
    bs.volume = Expression("x*y + 0.5*t", node_variables());
    d = build_domain(g, ds, delta, 1);
    c = std::make_unique<Constraints>(g, ds, d, bs, delta, nu, 1);
    src = std::make_unique<NodeFunction>(Expression("sin(x)*cos(y)*(1+t)", node_variables()), g, delta, nu, 1);
  }
  void initial(AlignedBuffer& u) const {
    for (std::int64_t n : d.omega) u[n] = std::cos(0.001 * double(n)) + 0.2;
  }
};

double rel_diff(const Case& c, const AlignedBuffer& a, const AlignedBuffer& b) {
  double d = 0, s = 0;
  for (std::int64_t l = 0; l < c.g.cells[1]; ++l)
    for (std::int64_t i = 0; i < c.g.cells[0]; ++i) {
      const std::int64_t n = c.g.padded_index(i, l, 0);
      d = std::max(d, std::abs(a[n] - b[n]));
      s = std::max(s, std::abs(b[n]));
    }
  return d / s;
}

// Fused stepper (cfg.precision) vs the generic stepper over the FFT operator, `steps` steps.
double fused_vs_generic(Integrator integ, ConstraintMethod m, Precision p, int steps) {
  Case c;
  const double dt = 0.5 * stability_constant(integ) /
                    stiffness_rate(c.g, c.k, c.nu, 1.0, m, m == ConstraintMethod::vp ? 0.5 : 0.0);
  const double pen = m == ConstraintMethod::vp ? 0.5 : 0.0;
  auto op = make_fft_operator(c.g, c.k, c.nu, std::nullopt, 1, Planner::estimate);
  auto gen = make_stepper(c.g, *op, c.d, *c.c, c.src.get(), StepperConfig{integ, m, dt, pen, 1});
  FftStepperConfig fc{integ, m, dt, pen, 1, Planner::estimate, p};
  auto fus = make_fft_linear_stepper(c.g, c.k, c.nu, c.d, *c.c, c.src.get(), fc);
  EXPECT_NE(fus, nullptr);
  AlignedBuffer a(c.g.padded_size()), b(c.g.padded_size());
  c.initial(a);
  c.initial(b);
  gen->initialize(a.data(), 0.0);
  fus->initialize(b.data(), 0.0);
  for (int n = 0; n < steps; ++n) {
    gen->step(a.data(), n);
    fus->step(b.data(), n);
  }
  // Float EC keeps its state in float between steps: u is current only after sync(); gather reads the state.
  EXPECT_EQ(fus->owns_state(), p == Precision::f32 && m == ConstraintMethod::ec);
  const std::vector<std::int64_t> probe{c.d.omega.front(), c.d.omega[c.d.omega.size() / 2], c.d.gamma.front()};
  const std::vector<double> before = fus->gather(b.data(), probe);
  fus->sync(b.data());
  for (std::size_t q = 0; q < probe.size(); ++q) EXPECT_EQ(before[q], b[probe[q]]);
  return rel_diff(c, b, a);
}

}  // namespace

// Double: the fused steps are the generic ones re-associated: agreement to round-off.
TEST(FusedFftStepper, EulerEcEqualsGeneric) {
  EXPECT_LE(fused_vs_generic(Integrator::euler, ConstraintMethod::ec, Precision::f64, 30), 1e-12);
}
TEST(FusedFftStepper, EulerVpEqualsGeneric) {
  EXPECT_LE(fused_vs_generic(Integrator::euler, ConstraintMethod::vp, Precision::f64, 30), 1e-12);
}
TEST(FusedFftStepper, Rk4EcEqualsGeneric) {
  EXPECT_LE(fused_vs_generic(Integrator::rk4, ConstraintMethod::ec, Precision::f64, 20), 1e-12);
}
TEST(FusedFftStepper, Rk4VpEqualsGeneric) {
  EXPECT_LE(fused_vs_generic(Integrator::rk4, ConstraintMethod::vp, Precision::f64, 20), 1e-12);
}
// Float (docs/benchmarks.md, "float tolerances"): the state is rounded to float every step; after tens of
// steps the relative difference from double is a few 1e-7 .. 1e-6; the test bound is 2e-5.
TEST(FusedFftStepper, FloatEulerEcWithinTolerance) {
  EXPECT_LE(fused_vs_generic(Integrator::euler, ConstraintMethod::ec, Precision::f32, 100), 2e-5);
}
TEST(FusedFftStepper, FloatEulerVpWithinTolerance) {
  EXPECT_LE(fused_vs_generic(Integrator::euler, ConstraintMethod::vp, Precision::f32, 100), 2e-5);
}
TEST(FusedFftStepper, FloatRk4EcWithinTolerance) {
  EXPECT_LE(fused_vs_generic(Integrator::rk4, ConstraintMethod::ec, Precision::f32, 50), 2e-5);
}
TEST(FusedFftStepper, FloatRk4VpIsNotFused) {
  EXPECT_FALSE(has_fused_fft_stepper(
      FftStepperConfig{Integrator::rk4, ConstraintMethod::vp, 1e-3, 1.0, 1, Planner::estimate, Precision::f32}));
}
