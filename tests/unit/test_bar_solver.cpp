// Unit tests of the bar solver: exactness, method equivalences, full = reduced EDM, bad specs.
#include <gtest/gtest.h>

#include <cmath>

#include "horizon/bar/bar_solver.hpp"

using namespace horizon::bar;

namespace {
BarSpec make(Method method, int n, int m, End left, End right, std::function<double(int, double)> load) {
  BarSpec s;
  s.method = method;
  s.n = n;
  s.m = m;
  s.left = left;
  s.right = right;
  s.load = std::move(load);
  return s;
}
double max_diff(const std::vector<double>& a, const std::vector<double>& b) {
  double d = 0;
  for (std::size_t i = 0; i < a.size(); ++i) d = std::max(d, std::abs(a[i] - b[i]));
  return d;
}
const End kFixed{EndType::dirichlet, 0.0};
const End kPull{EndType::neumann, 1.0};
}  // namespace

TEST(BarSolver, EveryMethodReproducesTheLinearSolution) {
  for (Method method : {Method::llem, Method::edm, Method::edm1, Method::edm2, Method::vhm})
    for (int m : {1, 2, 4, 8})
      for (bool full : {false, true}) {
        auto s = make(method, 40, m, kFixed, kPull, [](int, double) { return 0.0; });
        s.full_system = full;
        auto sol = solve_bar(s);
        for (std::size_t i = 0; i < sol.u.size(); ++i)
          ASSERT_NEAR(sol.u[i], sol.x[i], 1e-12) << method_name(method) << " m=" << m << " full=" << full;
      }
}

TEST(BarSolver, LinearSolutionWithDirichletAtBothEndsAndNeumannOnTheLeft) {
  // u = 2 + 3x: Dirichlet u(0) = 2, u(1) = 5; or EA u'(0) = 3 with u(1) = 5.
  for (Method method : {Method::llem, Method::edm, Method::vhm}) {
    auto a = solve_bar(make(method, 20, 4, {EndType::dirichlet, 2.0}, {EndType::dirichlet, 5.0},
                            [](int, double) { return 0.0; }));
    auto b = solve_bar(make(method, 20, 4, {EndType::neumann, 3.0}, {EndType::dirichlet, 5.0},
                            [](int, double) { return 0.0; }));
    for (std::size_t i = 0; i < a.u.size(); ++i) {
      EXPECT_NEAR(a.u[i], 2 + 3 * a.x[i], 1e-12);
      EXPECT_NEAR(b.u[i], 2 + 3 * b.x[i], 1e-11);
    }
  }
}

TEST(BarSolver, EdmAndVhmWithMEqualOneAreLlem) {
  auto load = [](int, double x) { return x * x; };
  auto llem = solve_bar(make(Method::llem, 32, 1, kFixed, kPull, load));
  for (Method method : {Method::edm, Method::edm1, Method::edm2, Method::vhm}) {
    auto other = solve_bar(make(method, 32, 1, kFixed, kPull, load));
    EXPECT_LT(max_diff(llem.u, other.u), 1e-12) << method_name(method);
  }
}

TEST(BarSolver, FullEdmEqualsReducedEdm) {
  auto load = [](int, double x) { return x * x + std::sin(3 * x); };
  for (Method method : {Method::edm, Method::edm1, Method::edm2})
    for (int m : {1, 2, 3, 4, 8})
      for (auto [left, right] : {std::pair{kFixed, kPull}, std::pair{End{EndType::neumann, -0.5}, kFixed},
                                  std::pair{kFixed, End{EndType::dirichlet, 1.5}}}) {
        auto s = make(method, 48, m, left, right, load);
        auto reduced = solve_bar(s);
        s.full_system = true;
        auto full = solve_bar(s);
        EXPECT_EQ(full.unknowns, 49 + 2 * m);
        EXPECT_EQ(reduced.unknowns, 49);
        EXPECT_LT(max_diff(reduced.u, full.u), 1e-12) << method_name(method) << " m=" << m;
      }
}

TEST(BarSolver, EdmTwoMakesTheQuadraticExactForAnyM) {
  // -u'' = 1, u(0) = 0, u'(1) = 1: u = x (4 - x) / 2 (Section 6.1).
  for (int m : {1, 2, 3, 4, 8}) {
    auto sol = solve_bar(make(Method::edm2, 64, m, kFixed, kPull, [](int, double) { return 1.0; }));
    for (std::size_t i = 0; i < sol.u.size(); ++i)
      EXPECT_NEAR(sol.u[i], sol.x[i] * (4 - sol.x[i]) / 2, 1e-12) << "m=" << m;
  }
  // Plain EDM does not (the point of the correction), LLEM and VHM do.
  auto edm = solve_bar(make(Method::edm, 64, 2, kFixed, kPull, [](int, double) { return 1.0; }));
  EXPECT_GT(std::abs(edm.u[64] - 1.5), 1e-3);
  auto vhm = solve_bar(make(Method::vhm, 64, 4, kFixed, kPull, [](int, double) { return 1.0; }));
  EXPECT_NEAR(vhm.u[64], 1.5, 1e-12);
}

TEST(BarSolver, RejectsSingularAndInconsistentSpecs) {
  auto zero = [](int, double) { return 0.0; };
  EXPECT_THROW(solve_bar(make(Method::vhm, 8, 2, {EndType::neumann, 1}, kPull, zero)), std::invalid_argument);
  EXPECT_THROW(solve_bar(make(Method::vhm, 1, 1, kFixed, kPull, zero)), std::invalid_argument);
  EXPECT_THROW(solve_bar(make(Method::edm, 4, 8, kFixed, kPull, zero)), std::invalid_argument);
  EXPECT_THROW(solve_bar(make(Method::vhm, 8, 0, kFixed, kPull, zero)), std::invalid_argument);
  EXPECT_THROW(parse_method("vhmm"), std::invalid_argument);
}

TEST(BarSolver, LargeBarSolvesAndStaysAccurate) {
  // n = 2e5: the banded solve is linear in n; the quadratic is exact for VHM up to round-off.
  auto sol = solve_bar(make(Method::vhm, 200000, 4, kFixed, kPull, [](int, double) { return 1.0; }));
  EXPECT_NEAR(sol.u.back(), 1.5, 1e-6);
}
