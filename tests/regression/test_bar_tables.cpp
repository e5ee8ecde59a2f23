// Regression: the example decks reproduce the printed digits of Prudhomme & Diehl (2020), Tables 1-8.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "support/run_deck.hpp"

using horizon::testing::run_example;

namespace {

/// Half a unit in the last printed digit of `printed` ("0.05098" -> 5e-6; "2.82455e-5" -> 5e-11).
double half_unit(const std::string& printed) {
  auto e = printed.find_first_of("eE");
  std::string mant = printed.substr(0, e);
  int exp10 = e == std::string::npos ? 0 : std::stoi(printed.substr(e + 1));
  auto dot = mant.find('.');
  int decimals = dot == std::string::npos ? 0 : int(mant.size() - dot - 1);
  return 0.5 * std::pow(10.0, exp10 - decimals);
}

/// The value rounds to the printed text.
::testing::AssertionResult rounds_to(double value, const std::string& printed) {
  double p = std::stod(printed), tol = half_unit(printed) * (1 + 1e-9);
  if (std::abs(value - p) <= tol) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << value << " does not round to " << printed;
}

/// The value truncates to the printed text (printed <= value < printed + one unit).
::testing::AssertionResult truncates_to(double value, const std::string& printed) {
  double p = std::stod(printed), unit = 2 * half_unit(printed);
  if (value >= p && value < p + unit) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << value << " does not truncate to " << printed;
}

/// Column `method` of a study summary, in run order.
std::vector<double> column(const nlohmann::json& s, const std::string& method, const std::string& key) {
  std::vector<double> v;
  for (const auto& r : s["runs"])
    if (r["method"] == method) v.push_back(r[key].get<double>());
  return v;
}

void expect_column(const nlohmann::json& s, const std::string& method, const std::string& key,
                   const std::vector<std::string>& printed) {
  auto v = column(s, method, key);
  ASSERT_EQ(v.size(), printed.size()) << method;
  for (std::size_t k = 0; k < v.size(); ++k) {
    if (printed[k] == "0") EXPECT_LT(v[k], 1e-12) << method << " run " << k;
    else EXPECT_TRUE(rounds_to(v[k], printed[k])) << method << " run " << k;
  }
}

}  // namespace

TEST(PaperTables, Table1QuadraticDeltaConvergence) {
  auto s = run_example("bar-quadratic-delta-convergence/deck.yaml");
  expect_column(s, "llem", "error", {"0", "0", "0", "0"});
  expect_column(s, "edm", "error", {"0.05098", "0.02443", "0.01202", "0.00596"});
  expect_column(s, "vhm", "error", {"0", "0", "0", "0"});
}

TEST(PaperTables, Table2CubicDeltaConvergence) {
  auto s = run_example("bar-cubic-delta-convergence/deck.yaml");
  // EDM column: the maximum is at x_{n-1}, so i = 1..n-1 and i = 1..n agree. The printed digits are the value
  // rounded to 6 decimals and then to 5 (0.0051752 -> 0.005175 -> "0.00517"; a single rounding gives
  // 0.00518); for the other three entries both roundings agree.
  auto edm = column(s, "edm", "error");
  ASSERT_EQ(edm.size(), 4u);
  const char* printed[] = {"0.02774", "0.01764", "0.00983", "0.00517"};
  for (std::size_t k = 0; k < 4; ++k) {
    double six = std::round(edm[k] * 1e6) / 1e6;
    char text[32];
    std::snprintf(text, sizeof text, "%.5f", six);
    EXPECT_EQ(std::string(text), printed[k]) << "run " << k << ": " << edm[k];
  }
  EXPECT_TRUE(rounds_to(edm[3], "0.00518"));
  EXPECT_EQ(column(s, "edm", "max_relative_error"), edm);
  // LLEM and VHM under the authors' convention (i = 1..n-1) and over i = 1..n (exactly h^2/4).
  auto llem = column(s, "llem", "error");
  EXPECT_TRUE(rounds_to(llem[0], "0.01481"));
  EXPECT_TRUE(truncates_to(llem[1], "0.00379")) << "0.0037951 is printed 0.00379 (not rounded)";
  EXPECT_TRUE(rounds_to(llem[2], "0.00096"));
  EXPECT_TRUE(rounds_to(llem[3], "0.00024"));
  auto vhm_all = column(s, "vhm", "max_relative_error");
  auto h = column(s, "vhm", "h");
  for (std::size_t k = 0; k < h.size(); ++k) EXPECT_NEAR(vhm_all[k], h[k] * h[k] / 4, 1e-12);
  auto llem_all = column(s, "llem", "max_relative_error");
  for (std::size_t k = 0; k < h.size(); ++k) EXPECT_NEAR(llem_all[k], h[k] * h[k] / 4, 1e-12);
}

TEST(PaperTables, Table3QuarticDeltaConvergence) {
  auto s = run_example("bar-quartic-delta-convergence/deck.yaml");
  expect_column(s, "llem", "error", {"0.03226", "0.00891", "0.00233", "0.00060"});
  expect_column(s, "edm", "error", {"0.00663", "0.01267", "0.00889", "0.00511"});
  expect_column(s, "vhm", "error", {"0.03617", "0.01085", "0.00294", "0.00076"});
}

TEST(PaperTables, Table4EdmCorrectionFactors) {
  auto s = run_example("bar-edm-correction/deck.yaml");
  expect_column(s, "edm", "error", {"0.00889", "0.00511", "0.00273", "0.00141"});
  expect_column(s, "edm1", "error", {"0.00105", "0.00092", "0.00056", "0.00030"});
  expect_column(s, "edm2", "error", {"0.00177", "0.00045", "0.00011", "2.82455e-5"});
}

TEST(PaperTables, Tables5And6MConvergenceWithTheAuthorsLoad) {
  auto s5 = run_example("bar-quartic-m-convergence-delta-0.25/deck.yaml", {"study.values=[2, 4, 8]"});
  expect_column(s5, "vhm", "error", {"0.00807", "0.00175", "0.00041"});
  auto s6 = run_example("bar-quartic-m-convergence-delta-0.125/deck.yaml", {"study.values=[2, 4, 8]"});
  expect_column(s6, "vhm", "error", {"0.00212", "0.00050", "7.28043e-5"});
}

TEST(PaperTables, Tables7And8SteepGradientWithTheAuthorsConventions) {
  auto s7 = run_example("bar-steep-gradient-eps-0.1/deck.yaml");
  expect_column(s7, "llem", "error", {"0.33801", "0.09258", "0.02421", "0.00618", "0.00155"});
  expect_column(s7, "vhm", "error", {"0.41703", "0.11686", "0.03086", "0.00788", "0.00197"});
  auto s8 = run_example("bar-steep-gradient-eps-0.01/deck.yaml");
  expect_column(s8, "llem", "error", {"1.41495", "0.37483", "0.09648", "0.02447", "0.00616"});
  expect_column(s8, "vhm", "error", {"1.78076", "0.47926", "0.12437", "0.03168", "0.00800"});
}
