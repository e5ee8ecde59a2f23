// The rational exponential integrator: the CF table's errors, RKL2/CN converging to it at order 2, the semigroup
// property (one jump = several), the long-time limit = the steady solve, FFT = direct, and its deck errors.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "horizon/core/deck.hpp"
#include "horizon/core/problem.hpp"
#include "horizon/diffusion/exponential.hpp"
#include "horizon/registry/registry.hpp"
#include "support/run_deck.hpp"
#include "support/scratch.hpp"

namespace {

const std::string& scratch() {
  static const std::string dir = horizon::testing::hz("expo");
  return dir;
}

// 1D, Dirichlet -1 / Neumann 0.5 faces by fictitious nodes, a steady source, a non-smooth start (u0 = 0 against the
// face value -1): the EC operator is nonsymmetric.
std::string deck1d(const std::string& time, const std::string& extra = "") {
  return "problem: diffusion\ndiffusivity: 0.2\nhorizon: 0.2\nkernel: {type: conic, c: 12/delta^3}\n"
         "domain:\n  omega: {lo: [-1], hi: [1]}\n  box: {lo: [-1.2], hi: [1.2]}\n"
         "boundary:\n  x-: {type: dirichlet, value: -1}\n  x+: {type: neumann, value: 0.5}\n"
         "discretization: {cells: [160], planner: estimate}\n"
         "time: {" + time + "}\ninitial: 0\nsource: 0.3*sin(pi*x) + 0.2\n"
         "probes: [[-0.9], [-0.5], [0.1], [0.55], [0.95]]\n"
         "output: {dir: " + scratch() + ", fields: false}\n" + extra;
}

// 2D, a disk cutout with a Dirichlet face, Neumann and Dirichlet box faces, constant data.
std::string deck2d(const std::string& time) {
  return "problem: diffusion\ndiffusivity: 1\nhorizon: 0.25\nkernel: {type: conic, c: 12/(pi*delta^4)}\n"
         "domain:\n  omega: {lo: [-1, -1], hi: [1, 1]}\n"
         "boundary:\n  x-: {type: dirichlet, value: 1}\n  x+: {type: dirichlet, value: 0}\n"
         "  y-: {type: neumann, value: 0}\n  y+: {type: dirichlet, value: 0.5*x}\n"
         "discretization: {cells: [40, 40], planner: estimate}\n"
         "time: {" + time + "}\ninitial: 0.25*(1+x)*x*(y+1)\n"
         "probes: [[-0.6, 0.2], [0.1, -0.5], [0.5, 0.5], [0.9, 0.9]]\n"
         "output: {dir: " + scratch() + ", fields: false}\n";
}

// Runs the deck (1 thread, quiet) into scratch(), emptied first unless `restart` names a checkpoint there.
nlohmann::json run(const std::string& text, const std::string& restart = "") {
  horizon::RunOptions o;
  o.quiet = true;
  o.threads = 1;
  if (restart.empty()) std::filesystem::remove_all(scratch());
  else o.restart = std::filesystem::path(scratch()) / restart;
  return horizon::testing::run_deck(horizon::Deck::from_string(text), scratch(), o);
}

double probe_diff(const nlohmann::json& a, const nlohmann::json& b) {
  double d = 0;
  for (std::size_t i = 0; i < a["probes"].size(); ++i)
    d = std::max(d, std::abs(a["probes"][i]["u"].get<double>() - b["probes"][i]["u"].get<double>()));
  return d;
}

std::string expo(double dt, double t, int degree = 12, const std::string& tol = "1e-13") {
  return "integrator: exponential, dt: " + std::to_string(dt) + ", t_final: " + std::to_string(t) +
         ", rational_degree: " + std::to_string(degree) + "}\nsolver: {tol: " + tol + ", restart: 80";
}

}  // namespace

// max |r(x) - e^x| over x <= 0: the tabulated value, equioscillating (reached, not just bounded), and the CF rate
// ~ 2 H^(n + 1/2) with Halphen's constant H = 1/9.28903 (to double-precision round-off at n = 14).
TEST(DiffusionExponential, CfTableErrors) {
  ASSERT_EQ(horizon::diffusion::cf_table().size(), 7u);
  for (const auto& a : horizon::diffusion::cf_table()) {
    ASSERT_EQ(int(a.poles.size()), a.degree / 2);
    double e = 0;
    for (int i = 0; i <= 200000; ++i) {
      const double x = i == 0 ? 0.0 : -std::pow(10.0, -6.0 + 11.0 * i / 200000.0);
      std::complex<double> r = a.r_inf;
      for (std::size_t j = 0; j < a.poles.size(); ++j) r += 2.0 * (a.residues[j] / (x - a.poles[j])).real();
      e = std::max(e, std::abs(r.real() - std::exp(x)));
    }
    const double bound = std::max(3.0 * std::pow(1.0 / 9.28903, a.degree + 0.5), 1e-13);
    std::printf("degree %2d: max error %.3e (table %.3e, CF rate bound %.3e)\n", a.degree, e, a.max_error, bound);
    EXPECT_LE(e, 1.05 * a.max_error) << a.degree;
    EXPECT_GE(e, 0.5 * a.max_error) << a.degree;
    EXPECT_LE(e, bound) << a.degree;
  }
  EXPECT_THROW(horizon::diffusion::cf_approximation(5), std::out_of_range);
}

// The exponential's result is the limit of the order-2 integrators: RKL2 (fixed stages) and CN errors against it fall
// at rate 2 as dt halves (1D and 2D, non-smooth start); its own error is far below theirs.
TEST(DiffusionExponential, Order2IntegratorsConvergeToIt) {
  auto ref1 = run(deck1d(expo(1.0, 1.0)));
  auto ref2 = run(deck2d(expo(0.5, 0.5)));
  struct Case {
    const char* integ;
    double dt;
    bool two_d;
  };
  for (const Case& c : {Case{"rkl2", 0.05, false}, Case{"cn", 0.05, false}, Case{"rkl2", 0.025, true},
                        Case{"cn", 0.025, true}}) {
    std::vector<double> e;
    for (double h : {c.dt, c.dt / 2, c.dt / 4}) {
      const std::string tm = std::string("integrator: ") + c.integ + ", dt: " + std::to_string(h) +
                             ", t_final: " + (c.two_d ? "0.5" : "1.0") + (std::string(c.integ) == "rkl2" ? ", stages: 12" : "") +
                             "}\nsolver: {tol: 1e-13";
      e.push_back(probe_diff(run(c.two_d ? deck2d(tm) : deck1d(tm)), c.two_d ? ref2 : ref1));
    }
    const double r1 = std::log2(e[0] / e[1]), r2 = std::log2(e[1] / e[2]);
    std::printf("%s %s: errors against the exponential %.3e %.3e %.3e, rates %.3f %.3f\n", c.two_d ? "2D" : "1D",
                c.integ, e[0], e[1], e[2], r1, r2);
    EXPECT_NEAR(r2, 2.0, 0.15) << c.integ;
    EXPECT_GT(r1, 1.7) << c.integ;
  }
}

// Exact in time: one jump to t = 1 equals four jumps of 0.25 (warm-started) and a ragged 0.3 + 0.3 + 0.3 + 0.1;
// at t = 300 (slowest mode nu (pi/4)^2 = 0.12: e^-37) the steady solve. The differences are the CF error (degree 12:
// 1.6e-12 of |u|) and GMRES's tolerance.
TEST(DiffusionExponential, SemigroupAndSteadyLimit) {
  auto one = run(deck1d(expo(1.0, 1.0)));
  auto four = run(deck1d(expo(0.25, 1.0)));
  auto ragged = run(deck1d(expo(0.3, 1.0)));
  const double d4 = probe_diff(one, four), dr = probe_diff(one, ragged);
  std::printf("one jump vs 4 jumps: %.3e; vs 0.3-steps: %.3e; GMRES iterations (1 jump, 6 poles) %lld\n", d4, dr,
              one["solver"]["krylov_iterations_total"].get<long long>());
  EXPECT_LT(d4, 1e-10);
  EXPECT_LT(dr, 1e-10);
  EXPECT_EQ(four["solver"]["linear_solves"].get<long long>(), 24);
  auto late = run(deck1d(expo(300.0, 300.0)));
  auto st = run(deck1d("mode: steady}\nsolver: {tol: 1e-13"));
  const double ds = probe_diff(late, st);
  std::printf("exponential t = 300 vs steady: %.3e\n", ds);
  EXPECT_LT(ds, 1e-9);
  // Degree 6: u(1) = u_s + e^{J}(u0 - u_s) is computed as r(J)(u0 - u_s) + u_s less the dropped (r(0) - 1) u_s, so
  // the error is at most E_6 (|u0 - u_s| + |u_s|) = 2 E_6 max|u_s| (u0 = 0) for a normal J; max|u_s| <= 1.1 x the
  // largest steady probe (2.92 at x = 0.95; u_s grows towards the Neumann face).
  double us = 0;
  for (const auto& p : st["probes"]) us = std::max(us, std::abs(p["u"].get<double>()));
  auto d6 = run(deck1d(expo(1.0, 1.0, 6)));
  const double e6 = probe_diff(d6, one), bound6 = 2 * horizon::diffusion::cf_approximation(6).max_error * 1.1 * us;
  std::printf("degree 6 vs 12: %.3e (bound %.3e)\n", e6, bound6);
  EXPECT_LT(e6, bound6);
  EXPECT_GT(e6, 0.05 * bound6);  // the degree matters: the comparison can fail
}

// A restart from a checkpoint (the warm starts are lost: the first step after it solves from 0) continues to the
// uninterrupted run's solution to the GMRES tolerance.
TEST(DiffusionExponential, RestartContinuesTheRun) {
  auto full = run(deck1d(expo(0.1, 1.0)));
  std::string ck_deck = deck1d(expo(0.1, 0.5));
  ck_deck.replace(ck_deck.find("fields: false}"), 14, "fields: false, checkpoint_every: 1}");
  (void)run(ck_deck);
  std::string cont = ck_deck;
  cont.replace(cont.find("t_final: 0.500000"), 17, "t_final: 1.000000");
  auto resumed = run(cont, "checkpoint_000005.h5");
  const double d = probe_diff(full, resumed);
  std::printf("restarted at t = 0.5 vs uninterrupted: %.3e\n", d);
  EXPECT_EQ(resumed["restarted_from_step"].get<long long>(), 5);
  EXPECT_LT(d, 1e-10);
}

// FFT and direct operators under the same integrator agree to round-off (same quadrature).
TEST(DiffusionExponential, FftMatchesDirect) {
  auto f = run(deck2d(expo(0.5, 0.5)));
  std::string dd = deck2d(expo(0.5, 0.5));
  dd.replace(dd.find("planner: estimate"), 17, "planner: estimate, operator: direct");
  auto d = run(dd);
  const double diff = probe_diff(f, d);
  std::printf("exponential fft vs direct: %.3e\n", diff);
  EXPECT_LT(diff, 1e-11);
}

TEST(DiffusionExponential, DeckErrors) {
  using horizon::testing::expect_input_error;
  auto make = [](const std::string& text) {
    return [text] { (void)horizon::registry::make_problem(horizon::Deck::from_string(text)); };
  };
  EXPECT_NO_THROW(make(deck1d("integrator: exponential, t_final: 1"))());  // dt: auto = one jump to t_final
  std::string src = deck1d("integrator: exponential, t_final: 1");
  src.replace(src.find("source: 0.3*sin(pi*x) + 0.2"), 27, "source: 0.3*sin(pi*x)*t");
  expect_input_error(make(src), {"time.integrator: exponential solves x' = J x + F(0) exactly for data constant in "
                                 "time, but source depends on t"});
  std::string bc = deck1d("integrator: exponential, t_final: 1");
  bc.replace(bc.find("value: -1"), 9, "value: -cos(t)");
  expect_input_error(make(bc), {"a boundary face value depends on t"});
  expect_input_error(make(deck1d("integrator: exponential, t_final: 1, rational_degree: 7")), {"even degree"});
  expect_input_error(make(deck1d("integrator: exponential, t_final: 1, rational_degree: 16")), {"rational_degree"});
  expect_input_error(make(deck1d("integrator: bdf2, dt: 0.1, t_final: 1, rational_degree: 6")), {"exponential only"});
  expect_input_error(make(deck1d("integrator: exponential, t_final: 1", "constraint: {method: vp, penalty: 0.01}\n")),
                     {"ec only"});
  expect_input_error(make(deck1d("integrator: exponential, t_final: 1", "precision: float\n")), {"precision"});
}
