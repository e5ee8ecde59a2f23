// time.lift: box: the lift W is the exact semi-discrete solution of the Omega box (F(W(t), t) = W'(t) to round-off for
// every alignment and condition it accepts), the lifted BDF2 run agrees with the plain one, and the decks it refuses.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "horizon/core/deck.hpp"
#include "horizon/diffusion/box_lift.hpp"
#include "horizon/diffusion/ec_system.hpp"
#include "horizon/diffusion/spec.hpp"
#include "horizon/diffusion/system.hpp"
#include "horizon/engine/domain.hpp"
#include "support/run_deck.hpp"

namespace horizon::diffusion {
namespace {

// A box deck: `dim` axes on [-1, 1] (box = Omega grown by delta = 0.1), `cells` per axis, the conditions per face
// (x-, x+, y-, ...) as YAML flow maps, u0 and extra top-level text.
std::string box_deck(int dim, int cells, const std::vector<std::string>& faces, const std::string& u0,
                     const std::string& extra = "") {
  const std::string lo = fmt::format("{}", fmt::join(std::vector<int>(std::size_t(dim), -1), ", "));
  const std::string hi = fmt::format("{}", fmt::join(std::vector<int>(std::size_t(dim), 1), ", "));
  const std::string c = fmt::format("{}", fmt::join(std::vector<int>(std::size_t(dim), cells), ", "));
  static const char* names[] = {"x-", "x+", "y-", "y+", "z-", "z+"};
  std::string bc = "boundary:\n  mirror: nearest\n";
  for (int f = 0; f < 2 * dim; ++f) bc += fmt::format("  {}: {}\n", names[f], faces[std::size_t(f)]);
  return fmt::format(
      "problem: diffusion\ndiffusivity: 2\nhorizon: 0.1\nkernel: {{type: conic}}\n"
      "domain:\n  omega: {{lo: [{}], hi: [{}]}}\n{}{}"
      "discretization: {{cells: [{}], planner: estimate}}\n"
      "time: {{dt: 0.01, t_final: 0.1, integrator: bdf2, rtol: 1e-4, atol: 1e-6, lift: box}}\n"
      "initial: \"{}\"\noutput: {{dir: out/lift, fields: false}}\n",
      lo, hi, extra, bc, c, u0);
}

const std::string kN = "{type: neumann, value: 0}";
std::string dirichlet(double v) { return fmt::format("{{type: dirichlet, value: {}}}", v); }

// max over Omega of |F(W(t), t) - W'(t)| / (nu beta max|W| + max|W'|) at a few times (measured <= 1.6e-15), and of
// |W(0) - u0|.
void expect_exact(const std::string& text, const char* what) {
  const Deck deck = Deck::from_string(text);
  const DiffusionSpec s = read_spec(deck.root());
  DiffusionSystem sys(s, make_decomposition(s), 1);
  EcSystem ec(sys);
  const BoxLift lift(s, sys.domain().omega);
  const auto& layer = lift.layer_of_omega();
  const std::size_t n = sys.domain().omega.size();
  std::vector<double> w(std::size_t(lift.nodes())), wd(w.size()), x(n), f(n);
  for (double t : {0.0, 1e-4, 3e-3, 0.05, 0.4}) {
    lift.tables(t, w.data(), wd.data());
    double wmax = 0, dmax = 0, err = 0;
    for (std::size_t q = 0; q < n; ++q) {
      x[q] = w[layer[q]];
      wmax = std::max(wmax, std::abs(x[q]));
      dmax = std::max(dmax, std::abs(wd[layer[q]]));
    }
    ec.rhs(x.data(), t, f.data(), true);
    for (std::size_t q = 0; q < n; ++q) err = std::max(err, std::abs(f[q] - wd[layer[q]]));
    const double scale = s.nu * sys.beta() * wmax + dmax;
    EXPECT_LT(err, 1e-13 * scale) << what << " at t = " << t << ": |F(W) - W'| = " << err << " against " << scale;
    if (t == 0) {  // W(0) = u0 on Omega
      const Grid& g = sys.local();
      double e0 = 0;
      std::vector<double> vars = {0, 0, 0, 0, 0, s.delta, s.nu};
      for (std::size_t q = 0; q < n; ++q) {
        const std::int64_t idx = sys.domain().omega[q], px = g.padded_x();
        const auto p = engine::node_point(g, idx % px, (idx / px) % g.cells[1], idx / px / g.cells[1]);
        std::copy(p.begin(), p.end(), vars.begin());
        e0 = std::max(e0, std::abs(x[q] - s.initial(vars.data())));
      }
      EXPECT_LT(e0, 1e-13) << what << ": W(0) - u0";
    }
    EXPECT_GT(dmax, 0.0) << what << ": a lift that does not move tests nothing";
  }
}

// 64 cells on 2.2: the faces lie 0.09 h beyond the outermost node layers (whole-sample mirror, the Dirichlet layers
// evolve on their own); 32 cells: 0.55 h (half-sample mirror about the midpoint).
TEST(BoxLift, ExactOnTheBoxForEveryAlignmentAndCondition) {
  expect_exact(box_deck(1, 64, {dirichlet(0.25), dirichlet(1)}, "0.3*cos(2*x)"), "1D Dirichlet, whole-sample");
  expect_exact(box_deck(1, 32, {dirichlet(0.25), dirichlet(1)}, "0.3*cos(2*x)"), "1D Dirichlet, half-sample");
  expect_exact(box_deck(1, 64, {kN, kN}, "x^3"), "1D Neumann, whole-sample");
  expect_exact(box_deck(1, 32, {kN, kN}, "x^3"), "1D Neumann, half-sample");
  expect_exact(box_deck(2, 64, {kN, kN, dirichlet(0), dirichlet(1)}, "0"), "2D Dirichlet on y, whole-sample");
  expect_exact(box_deck(2, 32, {dirichlet(-1), dirichlet(2), kN, kN}, "0.5 + x"), "2D Dirichlet on x, half-sample");
  expect_exact(box_deck(2, 64, {kN, kN, kN, kN}, "sin(3*y)"), "2D Neumann, u0 along y");
  expect_exact(box_deck(3, 32, {kN, kN, kN, kN, dirichlet(0), dirichlet(1)}, "0"), "3D Dirichlet on z, half-sample");
  expect_exact(box_deck(3, 44, {kN, kN, dirichlet(1), dirichlet(0), kN, kN}, "y^2"), "3D Dirichlet on y, whole-sample");
}

// EcSystem::lift_tables keeps the tables of the last two times asked valid together, whatever the order of hits.
TEST(BoxLift, TheLastTwoTablesAskedStayValid) {
  const DiffusionSpec s = read_spec(Deck::from_string(box_deck(1, 64, {dirichlet(0.25), dirichlet(1)}, "0")).root());
  DiffusionSystem sys(s, make_decomposition(s), 1);
  EcSystem ec(sys);
  const BoxLift lift(s, sys.domain().omega);
  ec.set_lift(&lift);
  std::vector<double> w1(std::size_t(lift.nodes())), d1(w1.size());
  lift.tables(1e-3, w1.data(), d1.data());
  ec.lift_tables(1e-3);
  ec.lift_tables(2e-3);
  const EcSystem::LiftTables t1 = ec.lift_tables(1e-3);  // a hit: 1e-3 is now the most recent
  ec.lift_tables(3e-3);                                  // must replace 2e-3, not 1e-3
  for (std::size_t r = 0; r < w1.size(); ++r) {
    ASSERT_EQ(t1.w[r], w1[r]) << r;
    ASSERT_EQ(t1.wdot[r], d1[r]) << r;
  }
}

// s with its first `from` replaced by `to` (the test must find it).
std::string with(const std::string& s, const std::string& from, const std::string& to) {
  const std::size_t p = s.find(from);
  EXPECT_NE(p, std::string::npos) << from;
  return p == std::string::npos ? s : s.substr(0, p) + to + s.substr(p + from.size());
}

// A 2D plate with a hole (zero flux on the hole's faces is not the box's): lifted and plain adaptive BDF2 agree to
// their tolerances at the probes, and the lifted run takes fewer steps (no initial layer at the Dirichlet face).
TEST(BoxLift, LiftedBdf2AgreesWithPlainBdf2AroundACutout) {
  const std::string cut =
      "domain:\n  omega: {lo: [-1, -1], hi: [1, 1]}\n  cutouts: [{shape: box, lo: [-0.5, -0.2], hi: [0.5, 0.2], "
      "boundary: {x-: {type: neumann, value: 0}, x+: {type: neumann, value: 0}, y-: {type: neumann, value: 0}, "
      "y+: {type: neumann, value: 0}}}]\n";
  std::string text = box_deck(2, 64, {kN, kN, dirichlet(0), dirichlet(1)}, "0",
                              "probes: [[0, 0.5], [0, -0.5], [0.8, 0], [0, 0.3]]\n");
  text = text.substr(0, text.find("domain:")) + cut + text.substr(text.find("boundary:"));
  auto run = [&](const std::string& lift, const std::string& rtol) {
    const std::string t = with(with(text, "lift: box", "lift: " + lift), "rtol: 1e-4", "rtol: " + rtol);
    const auto out = testing::fresh_dir("lift");
    RunOptions opt;
    opt.quiet = true;
    auto sum = testing::run_deck(Deck::from_string(t), out, opt);
    std::filesystem::remove_all(out);
    return sum;
  };
  const auto ref = run("none", "1e-7");
  const auto plain = run("none", "1e-4");
  const auto lifted = run("box", "1e-4");
  double e_plain = 0, e_lifted = 0;
  for (std::size_t p = 0; p < ref["probes"].size(); ++p) {
    const double r = ref["probes"][p]["u"];
    e_plain = std::max(e_plain, std::abs(double(plain["probes"][p]["u"]) - r));
    e_lifted = std::max(e_lifted, std::abs(double(lifted["probes"][p]["u"]) - r));
  }
  EXPECT_LT(e_lifted, 1e-4);
  EXPECT_LT(e_lifted, 3 * e_plain + 1e-6) << "the lift should not cost accuracy at the same tolerance";
  EXPECT_LT(int(lifted["steps"]), int(plain["steps"]));
}

void expect_refused(const std::string& text, const std::string& needle) {
  SCOPED_TRACE(needle);
  testing::expect_input_error([&] { read_spec(Deck::from_string(text).root()); }, {"time.lift", needle});
}

TEST(BoxLift, RefusesWhatItCannotLift) {
  const std::vector<std::string> z = {kN, kN, dirichlet(0), dirichlet(1)};
  expect_refused(with(box_deck(2, 64, z, "0"), "integrator: bdf2", "integrator: rkl2"),
                 "applies to time.integrator: bdf2");
  expect_refused(box_deck(2, 64, z, "x"), "varies along the Dirichlet axis y only");
  expect_refused(box_deck(2, 48, z, "0"), "spacings from its layer");  // faces 0.82 h out, 2 Gamma layers
  expect_refused(box_deck(2, 64, {"{type: neumann, value: 1}", kN, dirichlet(0), dirichlet(1)}, "0"),
                 "zero-flux Neumann faces (face x- has value 1)");
  expect_refused(box_deck(2, 64, {dirichlet(0), dirichlet(1), dirichlet(0), dirichlet(1)}, "0"),
                 "Dirichlet faces on one axis only");
  expect_refused(box_deck(2, 64, {kN, kN, kN, dirichlet(1)}, "0"), "the same condition type on both faces");
  expect_refused(box_deck(2, 64, {kN, kN, kN, kN}, "0"), "something to lift");
  expect_refused(with(box_deck(2, 64, z, "0"), "mirror: nearest", "mirror: interpolate"), "boundary.mirror: nearest");
}

}  // namespace
}  // namespace horizon::diffusion
