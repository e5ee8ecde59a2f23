// Unit tests of the bar stencils: interior, near-boundary and Neumann rows for m = 1, 2, 4, 8, and the EDM factors.
#include <gtest/gtest.h>

#include <cmath>

#include "horizon/bar/bar_solver.hpp"
#include "horizon/bar/stencil.hpp"

using namespace horizon::bar;

namespace {
BarSpec spec(Method method, int n, int m, EndType right = EndType::neumann) {
  BarSpec s;
  s.method = method;
  s.n = n;
  s.m = m;
  s.left = {EndType::dirichlet, 0.0};
  s.right = {right, 1.0};
  s.load = [](int, double) { return 0.0; };
  return s;
}
}  // namespace

TEST(BarStencil, CoefficientsAreTrapezoidWeightsOverDistance) {
  EXPECT_EQ(pd_coefficients(1), std::vector<double>({0.5}));
  EXPECT_EQ(pd_coefficients(2), std::vector<double>({1.0, 0.25}));
  auto c4 = pd_coefficients(4);
  ASSERT_EQ(c4.size(), 4u);
  EXPECT_DOUBLE_EQ(c4[2], 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(c4[3], 0.5 / 4.0);
  // Second moment: kappa h^2 sum_j c_j j^2 = EA for every m (the stencil is exact for quadratics).
  for (int m : {1, 2, 4, 8, 16}) {
    auto c = pd_coefficients(m);
    double moment = 0;
    for (int j = 1; j <= m; ++j) moment += c[j - 1] * j * j;
    EXPECT_NEAR(moment * 2.0 / (double(m) * m), 1.0, 1e-14) << "m = " << m;
  }
  EXPECT_THROW(pd_coefficients(0), std::invalid_argument);
}

TEST(BarStencil, InteriorRowM2IsEquation27) {
  // alpha = kappa delta^2 / (16 h^2) = EA / (8 h^2); row: -a, -4a, 10a, -4a, -a.
  auto d = assemble_dense(spec(Method::vhm, 8, 2));
  const double h = 1.0 / 8, a = 1.0 / (8 * h * h);
  const double expect[] = {-a, -4 * a, 10 * a, -4 * a, -a};
  for (int k = 0; k < 5; ++k) EXPECT_NEAR(d.A(4, 2 + k), expect[k], 1e-9);
}

TEST(BarStencil, ReducedEdmNearBoundaryRowM2IsFigure4) {
  auto d = assemble_dense(spec(Method::edm, 8, 2));
  const double h = 1.0 / 8, a = 1.0 / (8 * h * h);
  const double left[] = {-6 * a, 11 * a, -4 * a, -a};
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(d.A(1, k), left[k], 1e-9);
  const double right[] = {-a, -4 * a, 11 * a, -6 * a};  // row n-1, columns n-3..n (eq. 33)
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(d.A(7, 5 + k), right[k], 1e-9);
}

TEST(BarStencil, VhmNearBoundaryRowM2IsFigure6) {
  auto d = assemble_dense(spec(Method::vhm, 8, 2));
  const double h = 1.0 / 8, a = 1.0 / (8 * h * h);
  EXPECT_NEAR(d.A(1, 0), -8 * a, 1e-9);
  EXPECT_NEAR(d.A(1, 1), 16 * a, 1e-9);
  EXPECT_NEAR(d.A(1, 2), -8 * a, 1e-9);
  EXPECT_NEAR(d.A(1, 3), 0.0, 1e-12);
}

TEST(BarStencil, LlemRowsAndNeumannRowAreFigure7) {
  auto d = assemble_dense(spec(Method::llem, 8, 1));
  const double h = 1.0 / 8, b = 1.0 / (2 * h * h);
  EXPECT_NEAR(d.A(3, 2), -2 * b, 1e-9);
  EXPECT_NEAR(d.A(3, 3), 4 * b, 1e-9);
  EXPECT_NEAR(d.A(3, 4), -2 * b, 1e-9);
  EXPECT_NEAR(d.A(8, 6), b * h, 1e-9);
  EXPECT_NEAR(d.A(8, 7), -4 * b * h, 1e-9);
  EXPECT_NEAR(d.A(8, 8), 3 * b * h, 1e-9);
  EXPECT_DOUBLE_EQ(d.b(8), 1.0);
  // Dirichlet row scaled like the interior rows (EA/h^2).
  EXPECT_NEAR(d.A(0, 0), 1.0 / (h * h), 1e-9);
}

class BarStencilM : public ::testing::TestWithParam<int> {};

TEST_P(BarStencilM, RowsAnnihilateConstantsAndLinearsAndGiveEAuSecondForQuadratics) {
  const int m = GetParam();
  const int n = 4 * m + 4;
  const double h = 1.0 / n;
  for (Method method : {Method::llem, Method::edm, Method::edm2, Method::vhm}) {
    auto d = assemble_dense(spec(method, n, m));
    for (int i = 1; i < n; ++i) {
      double c0 = 0, c1 = 0, c2 = 0;
      for (int k = 0; k <= n; ++k) {
        double x = k * h - i * h;
        c0 += d.A(i, k);
        c1 += d.A(i, k) * x;
        c2 += d.A(i, k) * x * x / 2;
      }
      EXPECT_NEAR(c0, 0.0, 1e-7) << method_name(method) << " m=" << m << " row " << i;
      // Odd extension preserves linear functions: every row annihilates x - x_i.
      EXPECT_NEAR(c1 * h, 0.0, 1e-7) << method_name(method) << " m=" << m << " row " << i;
      // -L applied to (x - x_i)^2/2, i.e. u'' = 1 at x_i: -EA exactly, except plain EDM near the ends.
      bool near_end = std::min(i, n - i) < m;
      if (method != Method::edm || !near_end)
        EXPECT_NEAR(c2, -1.0, 1e-9) << method_name(method) << " m=" << m << " row " << i;
      else
        EXPECT_GT(c2, -1.0) << "plain EDM underestimates u'' within a horizon of the end (eq. 35)";
    }
    // Neumann row: EA (u_{n-2} - 4u_{n-1} + 3u_n) / (2h).
    EXPECT_NEAR(d.A(n, n - 2), 1.0 / (2 * h), 1e-9);
    EXPECT_NEAR(d.A(n, n - 1), -4.0 / (2 * h), 1e-9);
    EXPECT_NEAR(d.A(n, n), 3.0 / (2 * h), 1e-9);
  }
}

INSTANTIATE_TEST_SUITE_P(M, BarStencilM, ::testing::Values(1, 2, 4, 8));

TEST(BarStencil, AnalyticalFactorAtHalfIsEq18) {
  EXPECT_NEAR(edm_analytical_factor(0.5), 1.1068970192, 5e-11);
  EXPECT_DOUBLE_EQ(edm_analytical_factor(1.0), 1.0);
  EXPECT_THROW(edm_analytical_factor(0.0), std::invalid_argument);
  EXPECT_THROW(edm_analytical_factor(1.5), std::invalid_argument);
}

TEST(BarStencil, NumericalFactorIsEightSeventhsForM2) {
  EXPECT_DOUBLE_EQ(edm_numerical_factor(2, 1), 8.0 / 7.0);
  EXPECT_DOUBLE_EQ(edm_numerical_factor(2, 2), 1.0);
  EXPECT_DOUBLE_EQ(edm_numerical_factor(1, 1), 1.0);
  // m = 4, row 1: 1 / (1 - (2/16) (c_2 + 4 c_3 + 9 c_4)) = 1 / (1 - (1/8)(1/2 + 4/3 + 9/8)).
  EXPECT_NEAR(edm_numerical_factor(4, 1), 1.0 / (1.0 - (0.5 + 4.0 / 3.0 + 9.0 / 8.0) / 8.0), 1e-15);
}
