// Convergence: observed orders of LLEM, VHM (2) and EDM (1) in delta (m fixed) and of VHM in h (delta fixed).
#include <gtest/gtest.h>

#include <cmath>

#include "horizon/bar/bar_solver.hpp"
#include "support/run_deck.hpp"

using horizon::testing::run_example;

namespace {
std::vector<double> rates(const nlohmann::json& s, const std::string& method) {
  std::vector<double> r;
  for (const auto& run : s["runs"])
    if (run["method"] == method && !run["rate_max_relative_error"].is_null())
      r.push_back(run["rate_max_relative_error"].get<double>());
  return r;
}
}  // namespace

TEST(BarConvergence, DeltaConvergenceOrders) {
  // Quartic solution, m = 2, delta = 1/8 .. 1/512 (finer than Table 3, where the rates settle).
  auto s = run_example("bar-quartic-delta-convergence/deck.yaml",
                       {"study.values=[0.125, 0.0625, 0.03125, 0.015625, 0.0078125, 0.00390625]"});
  for (const char* m : {"llem", "vhm"}) {
    auto r = rates(s, m);
    ASSERT_EQ(r.size(), 5u);
    EXPECT_NEAR(r.back(), 2.0, 0.05) << m;
    for (double v : r) EXPECT_GT(v, 1.85) << m;
  }
  auto r = rates(s, "edm");
  EXPECT_NEAR(r.back(), 1.0, 0.1);
}

TEST(BarConvergence, EdmOneIsFirstOrderEdmTwoIsSecondOrderHere) {
  auto s = run_example("bar-edm-correction/deck.yaml", {"study.values=[64, 128, 256, 512, 1024]"});
  EXPECT_NEAR(rates(s, "edm1").back(), 1.0, 0.1);
  EXPECT_NEAR(rates(s, "edm2").back(), 2.0, 0.1);
}

TEST(BarConvergence, VhmMConvergenceWithEq37LoadIsSecondOrderInH) {
  // delta fixed at 1/4, h = delta/m: the discrete VHM solution converges to the peridynamic one, which for
  // the load x^2 + delta_v^2/12 is the quartic itself (Section 6.3).
  auto s = run_example("bar-quartic-m-convergence-delta-0.25/deck-eq37.yaml", {"study.values=[2, 4, 8, 16, 32, 64]"});
  auto r = rates(s, "vhm");
  ASSERT_EQ(r.size(), 5u);
  for (double v : r) EXPECT_NEAR(v, 2.0, 0.1);
}

TEST(BarConvergence, AuthorsLoadStopsConvergingBeyondM8) {
  auto s = run_example("bar-quartic-m-convergence-delta-0.25/deck.yaml", {"study.values=[2, 4, 8, 16]"});
  auto r = rates(s, "vhm");
  ASSERT_EQ(r.size(), 3u);
  EXPECT_GT(r[0], 1.9);
  EXPECT_LT(r[2], 0.0) << "the error grows from m = 8 to 16 with the load of the paper's code";
}

TEST(BarConvergence, SteepGradientVhmIsSecondOrder) {
  auto s = run_example("bar-steep-gradient-eps-0.1/deck-stated.yaml");
  std::vector<double> r;
  for (const auto& run : s["runs"])
    if (run["method"] == "vhm" && !run["rate_error"].is_null()) r.push_back(run["rate_error"].get<double>());
  ASSERT_EQ(r.size(), 4u);
  EXPECT_NEAR(r.back(), 2.0, 0.05);
}

namespace {
/// Observed orders from successive differences max_i |u_m(x_i) - u_{2m}(x_i)| at fixed delta = 1/4, h = delta/m.
std::vector<double> cauchy_rates(horizon::bar::Method method) {
  using namespace horizon::bar;
  std::vector<std::vector<double>> sols;
  std::vector<int> ns;
  for (int m : {2, 4, 8, 16, 32}) {
    BarSpec s;
    s.method = method;
    s.m = m;
    s.n = 4 * m;
    s.left = {EndType::dirichlet, 0};
    s.right = {EndType::neumann, 1};
    s.load = [](int, double x) { return x * x; };
    sols.push_back(solve_bar(s).u);
    ns.push_back(s.n);
  }
  std::vector<double> d, r;
  for (std::size_t k = 0; k + 1 < sols.size(); ++k) {
    double v = 0;
    for (int i = 0; i <= ns[k]; ++i) v = std::max(v, std::abs(sols[k][i] - sols[k + 1][2 * i]));
    d.push_back(v);
  }
  for (std::size_t k = 1; k < d.size(); ++k) r.push_back(std::log2(d[k - 1] / d[k]));
  return r;
}
}  // namespace

TEST(BarConvergence, InHAtFixedDeltaLlemAndVhmAreSecondOrderPlainEdmDoesNotConverge) {
  using horizon::bar::Method;
  for (Method m : {Method::llem, Method::vhm}) {
    auto r = cauchy_rates(m);
    ASSERT_EQ(r.size(), 3u);
    for (double v : r) EXPECT_NEAR(v, 2.0, 0.1);
  }
  // Plain EDM: the rows within delta of an end weight u'' by 4s - (3 - 2 ln s) s^2 (eq. 17), which vanishes as
  // s = x/delta -> 0, so refining h at fixed delta adds ever weaker rows and the solutions drift apart.
  for (double v : cauchy_rates(Method::edm)) EXPECT_LT(v, 0.0);
}
