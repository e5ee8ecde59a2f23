// Unit tests of the diffusion kernels and operators: FFT = direct (1D/2D/3D, linear/nonlinear), beta^N vs analytic.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "horizon/engine/fft.hpp"
#include "horizon/diffusion/kernel.hpp"
#include "horizon/engine/node_function.hpp"
#include "horizon/diffusion/operator.hpp"

using namespace horizon::diffusion;
using horizon::Expression;

namespace {

Grid make_grid(int dim, std::int64_t n, double L) {
  Grid g;
  g.dim = dim;
  for (int a = 0; a < dim; ++a) {
    g.cells[a] = n + a;  // different sizes per axis (odd/even), catches axis mix-ups
    g.lo[a] = -0.5 * L;
    g.spacing[a] = L / double(g.cells[a]);
  }
  return g;
}

double compare(int dim, std::int64_t n, const Kernel& k, bool nonlinear, bool same) {
  Grid g = make_grid(dim, n, 2.0);
  std::optional<NonlinearSpec> nl;
  if (nonlinear) {
    Expression f(same ? "u" : "1 + u^2 + 0.1*x", node_variables());
    Expression h(same ? "u" : "2 + sin(u) + y*t", node_variables());
    nl = NonlinearSpec{f, h};
  }
  auto fft = make_fft_operator(g, k, 0.7, nl, 1, Planner::estimate);
  auto dir = make_direct_operator(g, k, 0.7, nl, 1);
  AlignedBuffer u(g.padded_size()), a(g.padded_size()), b(g.padded_size());
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> U(-1, 1);
  for (std::int64_t l = 0; l < g.cells[2]; ++l)
    for (std::int64_t j = 0; j < g.cells[1]; ++j)
      for (std::int64_t i = 0; i < g.cells[0]; ++i) u[g.padded_index(i, j, l)] = 1.0 + U(rng);
  fft->apply(u.data(), a.data(), 0.3);
  dir->apply(u.data(), b.data(), 0.3);
  EXPECT_EQ(fft->beta(), dir->beta());
  double diff = 0, scale = 0;
  for (std::int64_t m = 0; m < g.padded_size(); ++m) {
    diff = std::max(diff, std::abs(a[m] - b[m]));
    scale = std::max(scale, std::abs(b[m]));
  }
  EXPECT_GT(scale, 0.0);
  return diff / scale;
}

}  // namespace

TEST(DiffusionOperator, FftEqualsDirect1DLinear) {
  EXPECT_LE(compare(1, 200, Kernel(KernelType::conic, 0.2, 12 / 0.008), false, false), 1e-12);
}
TEST(DiffusionOperator, FftEqualsDirect1DNonlinear) {
  EXPECT_LE(compare(1, 128, Kernel(KernelType::conic, 0.3, 1.0), true, false), 1e-12);
  EXPECT_LE(compare(1, 128, Kernel(KernelType::conic, 0.3, 1.0), true, true), 1e-12);
}
TEST(DiffusionOperator, FftEqualsDirect2D) {
  EXPECT_LE(compare(2, 40, Kernel(KernelType::conic, 0.3, 0.2), false, false), 1e-12);
  EXPECT_LE(compare(2, 40, Kernel(KernelType::conic, 0.3, 0.2), true, true), 1e-12);
  EXPECT_LE(compare(2, 32, Kernel(KernelType::constant, 0.25, 1.0), true, false), 1e-12);
}
TEST(DiffusionOperator, FftEqualsDirect3D) {
  EXPECT_LE(compare(3, 16, Kernel(KernelType::inverse_square, 0.4), false, false), 1e-12);
  EXPECT_LE(compare(3, 14, Kernel(KernelType::conic, 0.45, 1.0), true, true), 1e-12);
  EXPECT_LE(compare(3, 12, Kernel(KernelType::conic, 0.5, 1.0), true, false), 1e-12);
}

// precision: float through the EC system: the float-transform linear operator equals the double one to float
// round-off (relative to max |nu beta u|, the size of the terms it differences), padding zeroed, the same beta.
TEST(DiffusionOperator, FloatOperatorMatchesDouble) {
  for (int dim : {1, 2, 3}) {
    Grid g = make_grid(dim, dim == 3 ? 20 : dim == 2 ? 48 : 300, 2.0);
    Kernel k(dim == 3 ? KernelType::inverse_square : KernelType::conic, 0.3, 1.0);
    auto d = make_fft_operator(g, k, 0.7, std::nullopt, 1, Planner::estimate);
    auto f = make_float_fft_operator(g, k, 0.7, 1, Planner::estimate);
    EXPECT_EQ(d->beta(), f->beta());
    AlignedBuffer u(g.padded_size()), a(g.padded_size()), b(g.padded_size());
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> U(-1, 1);
    double umax = 0;
    for (std::int64_t l = 0; l < g.cells[2]; ++l)
      for (std::int64_t j = 0; j < g.cells[1]; ++j)
        for (std::int64_t i = 0; i < g.cells[0]; ++i) {
          u[g.padded_index(i, j, l)] = 1.0 + U(rng);
          umax = std::max(umax, std::abs(u[g.padded_index(i, j, l)]));
        }
    for (std::int64_t m = 0; m < g.padded_size(); ++m) b[m] = 99.0;  // padding must come back zero
    d->apply(u.data(), a.data(), 0.0);
    f->apply(u.data(), b.data(), 0.0);
    double diff = 0, pad = 0;
    for (std::int64_t l = 0; l < g.cells[2]; ++l)
      for (std::int64_t j = 0; j < g.cells[1]; ++j)
        for (std::int64_t i = 0; i < g.padded_x(); ++i) {
          const std::int64_t m = g.padded_index(0, j, l) + i;
          if (i < g.cells[0]) diff = std::max(diff, std::abs(a[m] - b[m]));
          else pad = std::max(pad, std::abs(b[m]));
        }
    const double scale = 0.7 * d->beta() * umax;
    EXPECT_EQ(pad, 0.0) << dim;
    EXPECT_LE(diff / scale, 2e-6) << dim;
    EXPECT_GT(diff / scale, 1e-10) << dim << ": the float path should differ from double by float round-off";
  }
}

TEST(DiffusionKernel, ExpressionKernelMatchesBuiltin) {
  Kernel a(KernelType::conic, 0.2, 3.0);
  Kernel b(KernelType::expression, 0.2, 1.0, Expression("3*(1-r/delta)", {"r", "delta"}));
  for (double r : {0.0, 0.05, 0.1, 0.2, 0.25}) EXPECT_DOUBLE_EQ(a(r), b(r));
  EXPECT_EQ(a(0.25), 0.0);
  EXPECT_EQ(Kernel(KernelType::inverse_square, 0.1)(0.0), 0.0);  // singular kernel: mu(0) = 0
}

TEST(DiffusionKernel, DiscreteBetaApproachesAnalytic) {
  // 1D conic, c = 12/delta^3: beta = 12/delta^2 (eq. 48). 2D conic c: beta = c pi delta^2 / 3.
  const double d = 0.2;
  Grid g = make_grid(1, 1 << 14, 2.4);
  double b1 = discrete_beta(g, Kernel(KernelType::conic, d, 12 / (d * d * d)));
  EXPECT_NEAR(b1 / (12 / (d * d)), 1.0, 1e-6);
  Grid g2;
  g2.dim = 2;
  g2.cells = {1024, 1024, 1};
  g2.spacing = {2.8 / 1024, 2.8 / 1024, 1};
  double b2 = discrete_beta(g2, Kernel(KernelType::conic, 0.4, 0.2));
  EXPECT_NEAR(b2 / (0.2 * std::numbers::pi * 0.16 / 3), 1.0, 1e-3);
  // The discrete sum is not the integral at coarse m (this is why beta^N must be the sum).
  Grid gc = make_grid(1, 64, 2.4);
  double bc = discrete_beta(gc, Kernel(KernelType::conic, d, 12 / (d * d * d)));
  EXPECT_GT(std::abs(bc / (12 / (d * d)) - 1.0), 1e-4);
}

TEST(DiffusionKernel, SymbolIsRealEvenAndBounded) {
  Grid g = make_grid(2, 32, 2.0);
  Kernel k(KernelType::conic, 0.3, 1.0);
  auto s = kernel_symbol(g, k);
  double b = discrete_beta(g, k);
  EXPECT_NEAR(s[0], b, 1e-12 * b);  // the k = 0 mode is beta^N
  for (double v : s) EXPECT_LE(v, b * (1 + 1e-12));
}
