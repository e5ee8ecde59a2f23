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
#include "horizon/diffusion/rkl2.hpp"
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

// The 3D cube of Section 5.3 at 32^3 (u = 0 / 1 on z-/z+, zero flux elsewhere and on the penny's faces), as a lifted
// EcSystem and a plain one on the same system: `precision` float or double.
struct PennyCube {
  std::string text;
  Deck deck;
  DiffusionSpec spec;
  DiffusionSystem sys;
  EcSystem lifted, plain;
  BoxLift lift;
  explicit PennyCube(const std::string& precision)
      : text(penny_text(precision)), deck(Deck::from_string(text)), spec(read_spec(deck.root())),
        sys(spec, make_decomposition(spec), 1), lifted(sys), plain(sys), lift(spec, sys.domain().omega) {
    lifted.set_lift(&lift);
  }
  static std::string penny_text(const std::string& precision) {
    std::string t = box_deck(3, 32, {kN, kN, kN, kN, dirichlet(0), dirichlet(1)}, "0", "precision: " + precision + "\n");
    const std::string cut =
        "domain:\n  omega: {lo: [-1, -1, -1], hi: [1, 1, 1]}\n  cutouts: [{shape: cylinder, center: [0, 0, 0], "
        "radius: 0.7, half_length: 0.1, axis: z, boundary: {top: {type: neumann, value: 0}, bottom: {type: neumann, "
        "value: 0}}}]\n";
    return t.substr(0, t.find("domain:")) + cut + t.substr(t.find("precision:"));
  }
  // v on Omega: amp sin(3x) cos(2y) (1 + z) plus a bump at the penny's rim.
  std::vector<double> smooth(double amp) const {
    const Grid& g = sys.local();
    std::vector<double> v(sys.domain().omega.size());
    for (std::size_t q = 0; q < v.size(); ++q) {
      const std::int64_t idx = sys.domain().omega[q], px = g.padded_x();
      const auto p = engine::node_point(g, idx % px, (idx / px) % g.cells[1], idx / px / g.cells[1]);
      v[q] = amp * (std::sin(3 * p[0]) * std::cos(2 * p[1]) * (1 + p[2]) +
                    std::exp(-20 * ((std::hypot(p[0], p[1]) - 0.7) * (std::hypot(p[0], p[1]) - 0.7) + p[2] * p[2])));
    }
    return v;
  }
};

// With the lift the transform sees E_0(v) + D(t) (D on the penny's Gamma nodes only) instead of E(v + W): the same
// F(v + W(t), t) - W'(t) to round-off, where the box's own Gamma nodes take W from the same maps and L W_B = W'.
TEST(BoxLift, TheLiftedRightSideIsThePlainOneMinusWdotAroundACutout) {
  PennyCube c("double");
  const auto& layer = c.lift.layer_of_omega();
  const std::size_t n = c.sys.domain().omega.size();
  std::vector<double> w(std::size_t(c.lift.nodes())), wd(w.size()), u(n), fl(n), fp(n);
  for (double t : {0.0, 2e-3, 0.05, 0.3}) {
    const std::vector<double> v = c.smooth(0.05);
    c.lift.tables(t, w.data(), wd.data());
    double umax = 0, dmax = 0, err = 0, fmax = 0;
    for (std::size_t q = 0; q < n; ++q) {
      u[q] = v[q] + w[layer[q]];
      umax = std::max(umax, std::abs(u[q]));
      dmax = std::max(dmax, std::abs(wd[layer[q]]));
    }
    c.lifted.rhs(v.data(), t, fl.data(), true);
    c.plain.rhs(u.data(), t, fp.data(), true);
    for (std::size_t q = 0; q < n; ++q) {
      err = std::max(err, std::abs(fl[q] - (fp[q] - wd[layer[q]])));
      fmax = std::max(fmax, std::abs(fl[q]));
    }
    const double scale = c.spec.nu * c.sys.beta() * umax + dmax;
    EXPECT_LT(err, 1e-13 * scale) << "t = " << t << ": |F_v - (F(v + W) - W')| = " << err << " against " << scale;
    EXPECT_GT(fmax, 1e-3 * scale) << "a right side that vanishes tests nothing";
    // forcing(t) is F_v(0, t) = [L D(t)]_Omega.
    std::vector<double> zero(n, 0.0), g(n), g0(n);
    c.lifted.forcing(t, g.data());
    c.lifted.rhs(zero.data(), t, g0.data(), true);
    double gerr = 0;
    for (std::size_t q = 0; q < n; ++q) gerr = std::max(gerr, std::abs(g[q] - g0[q]));
    EXPECT_LT(gerr, 1e-13 * scale) << "t = " << t << ": forcing against F_v(0)";
  }
}

// Float transforms round relative to the transformed field's norm: with the lift that field is v-sized, so the float
// right side of a small v is much closer to the double one than the unlifted float evaluation of u = v + W.
TEST(BoxLift, FloatRoundOffScalesWithVNotU) {
  PennyCube c("float");
  ASSERT_TRUE(c.lifted.single());
  const auto& layer = c.lift.layer_of_omega();
  const std::size_t n = c.sys.domain().omega.size();
  std::vector<double> w(std::size_t(c.lift.nodes())), u(n), ff(n), fd(n);
  const double t = 0.05;
  const std::vector<double> v = c.smooth(1e-3);
  c.lift.tables(t, w.data(), nullptr);
  for (std::size_t q = 0; q < n; ++q) u[q] = v[q] + w[layer[q]];
  auto diff = [&] {
    double e = 0;
    for (std::size_t q = 0; q < n; ++q) e = std::max(e, std::abs(ff[q] - fd[q]));
    return e;
  };
  c.lifted.rhs(v.data(), t, ff.data(), false);
  c.lifted.rhs(v.data(), t, fd.data(), true);
  const double e_lifted = diff();
  c.plain.rhs(u.data(), t, ff.data(), false);
  c.plain.rhs(u.data(), t, fd.data(), true);
  const double e_plain = diff();
  EXPECT_GT(e_lifted, 0.0) << "float transforms that round nothing test nothing";
  EXPECT_LT(e_lifted, 0.1 * e_plain) << "lifted float error " << e_lifted << ", plain " << e_plain;
  std::printf("float - double right side, max over Omega: lifted %.3e, plain %.3e\n", e_lifted, e_plain);
}

// Float RKL2 stages in the increment form (Rkl2Step::set_increment_form) transform d_j = Y_j - Y_0, not Y_j: one
// step of the unlifted cube from u = W(t) + v (|u| up to 1) agrees with the double step, and F(Y_s) with the double
// F, far closer than float stages that carry Y_j, whose round-off is relative to |u| instead of |d| ~ h |F|.
TEST(BoxLift, FloatIncrementStagesRoundRelativeToTheIncrement) {
  PennyCube c("float");
  EcSystem& ec = c.plain;
  ASSERT_TRUE(ec.single());
  ASSERT_TRUE(ec.increments());
  const auto& layer = c.lift.layer_of_omega();
  const std::size_t n = c.sys.domain().omega.size();
  const double t = 0.02, h = 30 * c.spec.time.safety / c.spec.time.rate;  // (s^2 + s - 2)/2 >= 30: 8 stages
  std::vector<double> w(std::size_t(c.lift.nodes())), u = c.smooth(0.05);
  c.lift.tables(t, w.data(), nullptr);
  for (std::size_t q = 0; q < n; ++q) u[q] += w[layer[q]];
  std::vector<double> f0(n), yd(n), yi(n), yp(n), fd(n), fi(n), fp(n);
  ec.rhs(u.data(), t, f0.data(), true);
  Rkl2Step rk(ec, c.spec.time.rate, c.spec.time.safety);
  const int s = rk.stages(h);
  ASSERT_GE(s, 4);
  auto step = [&](bool precise, bool increments, std::vector<double>& y, std::vector<double>& f1) {
    rk.set_precise_stages(precise);
    rk.set_increment_form(increments);
    rk.take(u.data(), f0.data(), t, h, s, y.data());
    rk.rhs_of_last(t + h, f1.data());
  };
  step(true, true, yd, fd);    // double stages (the increment form applies to float ones only)
  step(false, true, yi, fi);   // float increments
  step(false, false, yp, fp);  // float stages carrying Y_j
  double dmax = 0, umax = 0, ei = 0, ep = 0, gi = 0, gp = 0, fmax = 0;
  for (std::size_t q = 0; q < n; ++q) {
    dmax = std::max(dmax, std::abs(yd[q] - u[q]));
    umax = std::max(umax, std::abs(u[q]));
    ei = std::max(ei, std::abs(yi[q] - yd[q]));
    ep = std::max(ep, std::abs(yp[q] - yd[q]));
    gi = std::max(gi, std::abs(fi[q] - fd[q]));
    gp = std::max(gp, std::abs(fp[q] - fd[q]));
    fmax = std::max(fmax, std::abs(fd[q]));
  }
  std::printf("float - double RKL2 step (s = %d, max|u| %.2f, max|d| %.3e): increments %.3e, Y_j stages %.3e; "
              "F(Y_s): %.3e, %.3e of %.3e\n", s, umax, dmax, ei, ep, gi, gp, fmax);
  EXPECT_GT(dmax, 1e-3) << "a step that does not move tests nothing";
  EXPECT_LT(dmax, 0.2 * umax) << "the increment should be small against the state for this test to mean anything";
  EXPECT_GT(ei, 0.0) << "float stages that round nothing test nothing";
  EXPECT_LT(ei, 0.3 * ep) << "increments " << ei << ", float stages carrying Y_j " << ep;
  EXPECT_LT(gi, 0.3 * gp) << "F(Y_s): increments " << gi << ", float stages carrying Y_j " << gp;

  // Lifted: the stages' transforms add D(t_j) - D(t_0) (the penny's Gamma data move with W): the float increment
  // step is the double one to float round-off of d.
  Rkl2Step rl(c.lifted, c.spec.time.rate, c.spec.time.safety);
  const std::vector<double> v = c.smooth(0.05);
  c.lifted.rhs(v.data(), t, f0.data(), true);
  for (bool precise : {true, false}) {
    rl.set_precise_stages(precise);
    rl.take(v.data(), f0.data(), t, h, s, (precise ? yd : yi).data());
    rl.rhs_of_last(t + h, (precise ? fd : fi).data());
  }
  double dl = 0, el = 0, gl = 0;
  for (std::size_t q = 0; q < n; ++q) {
    dl = std::max(dl, std::abs(yd[q] - v[q]));
    el = std::max(el, std::abs(yi[q] - yd[q]));
    gl = std::max(gl, std::abs(fi[q] - fd[q]));
  }
  std::printf("lifted: max|d| %.3e, float - double step %.3e, F(Y_s) %.3e\n", dl, el, gl);
  EXPECT_GT(dl, 1e-3);
  EXPECT_LT(el, 1e-5 * dl);
  EXPECT_LT(gl, 1e-5 * fmax);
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
