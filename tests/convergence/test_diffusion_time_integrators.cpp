// Temporal orders of RKL2, CN, BDF2, backward Euler (1D, 2D linear, 2D nonlinear), agreement with Euler, steady vs
// transient, adaptive BDF2 and RKL2, the persistent GMRES workspace.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "horizon/core/deck.hpp"
#include "horizon/core/errors.hpp"
#include "horizon/core/output.hpp"
#include "horizon/core/problem.hpp"
#include "horizon/registry/registry.hpp"
#include "horizon/diffusion/stepper.hpp"
#include "horizon/diffusion/system.hpp"
#include "horizon/engine/decomposition.hpp"
#include "horizon/engine/krylov.hpp"
#include "horizon/diffusion/rkl2.hpp"
#include "support/device_cases.hpp"

namespace {

// One scratch directory per test process: ctest runs test cases of this binary in parallel.
const std::string& scratch() {
  static const std::string dir =
      (std::filesystem::temp_directory_path() / ("horizon-tint-" + std::to_string(::getpid()))).string();
  return dir;
}

// RKL2 stage count of the order tests: fixed, so that the error constant does not change with dt.
std::string rkl2_stages(const std::string& integ, int s) { return integ == "rkl2" && s > 0 ? ", stages: " + std::to_string(s) : ""; }
int g_stages = 0;

// Section 5.1 problem (1D, Dirichlet faces by fictitious nodes), N = 192 so that m = 1.6.
std::string deck1d(const std::string& integ, double dt, double t_final, const std::string& extra = "") {
  return "problem: diffusion\ndiffusivity: 0.2\nhorizon: 0.2\nkernel: {type: conic, c: 12/delta^3}\n"
         "domain:\n  omega: {lo: [-1], hi: [1]}\n  box: {lo: [-1.2], hi: [1.2]}\n"
         "boundary:\n  x-: {type: dirichlet, value: -1}\n  x+: {type: dirichlet, value: 1}\n"
         "discretization: {cells: [192], planner: estimate}\n"
         "time: {dt: " + std::to_string(dt) + ", t_final: " + std::to_string(t_final) + ", integrator: " + integ +
         ", force_dt: true" + rkl2_stages(integ, g_stages) + "}\nsolver: {tol: 1e-12}\ninitial: x + sin(pi*x)\n"
         "source: nu*(24/(delta^4*pi^2)*(cos(pi*delta)-1) + 12/delta^2 - 1)*exp(-nu*t)*sin(pi*x)\n"
         "probes: [[-0.7], [-0.3], [0.1], [0.55], [0.8], [0.97]]\n"
         "output: {dir: " + scratch() + ", fields: false}\n" + extra;
}

// 2D linear, local Dirichlet faces (one time-dependent) and a time-dependent source: nonsymmetric EC operator.
std::string deck2d(const std::string& integ, double dt, double t_final) {
  return "problem: diffusion\ndiffusivity: 1\nhorizon: 0.25\nkernel: {type: conic, c: 12/(pi*delta^4)}\n"
         "domain:\n  omega: {lo: [-1, -1], hi: [1, 1]}\n"
         "boundary:\n  x-: {type: dirichlet, value: sin(2*t)}\n  x+: {type: dirichlet, value: 0}\n"
         "  y-: {type: neumann, value: 0}\n  y+: {type: dirichlet, value: 0.5*y*x}\n"
         "discretization: {cells: [40, 40], planner: estimate}\n"
         "time: {dt: " + std::to_string(dt) + ", t_final: " + std::to_string(t_final) + ", integrator: " + integ +
         ", force_dt: true" + rkl2_stages(integ, g_stages) + "}\nsolver: {tol: 1e-12}\ninitial: 0.25*(1+x)*x*(y+1)\n"
         "source: cos(3*t)*(1-x^2)*exp(y)\n"
         "probes: [[-0.6, 0.2], [0.1, -0.5], [0.5, 0.5], [0.9, 0.9]]\n"
         "output: {dir: " + scratch() + ", fields: false}\n";
}

// Section 5.2 problem (2D nonlinear, volume constraint), coarse.
std::string deck2dnl(const std::string& integ, double dt, double t_final) {
  return "problem: diffusion\ndiffusivity: 1\nhorizon: 0.4\nkernel: {type: conic, c: 0.2}\nnonlinear: {f: u, h: u}\n"
         "domain:\n  omega: {lo: [-1, -1], hi: [1, 1]}\n  box: {lo: [-1.4, -1.4], hi: [1.4, 1.4]}\n  gamma: complement\n"
         "boundary: {volume: exp(-0.2*t)*(1-x^2)*(1-y^2)}\n"
         "discretization: {cells: [32, 32], planner: estimate}\n"
         "time: {dt: " + std::to_string(dt) + ", t_final: " + std::to_string(t_final) + ", integrator: " + integ +
         ", force_dt: true" + rkl2_stages(integ, g_stages) + "}\ninitial: (1-x^2)*(1-y^2)\n"
         "source: -0.2*exp(-0.2*t)*(1-x^2)*(1-y^2)\n"
         "probes: [[0, 0], [0.5, 0.5], [-0.3, 0.8]]\n"
         "output: {dir: " + scratch() + ", fields: false}\n";
}

nlohmann::json run(const horizon::Deck& deck) {
  auto p = horizon::registry::make_problem(deck);
  std::filesystem::remove_all(scratch());
  horizon::OutputDir out(p->output_dir(), true);
  horizon::RunOptions o;
  o.quiet = true;
  o.threads = 1;
  return p->run(out, o);
}

nlohmann::json run(const std::string& text) { return run(horizon::Deck::from_string(text)); }

double probe_diff(const nlohmann::json& a, const nlohmann::json& b) {
  double d = 0;
  for (std::size_t i = 0; i < a["probes"].size(); ++i)
    d = std::max(d, std::abs(a["probes"][i]["u"].get<double>() - b["probes"][i]["u"].get<double>()));
  return d;
}

// Errors at dt, dt/2, dt/4 against `ref`; returns the two observed rates.
template <class Deck>
std::pair<double, double> rates(Deck deck, const std::string& integ, double dt, double t, const nlohmann::json& ref) {
  std::vector<double> e;
  for (double h : {dt, dt / 2, dt / 4}) e.push_back(probe_diff(run(deck(integ, h, t)), ref));
  double r1 = std::log2(e[0] / e[1]), r2 = std::log2(e[1] / e[2]);
  std::printf("%-15s dt %.4g: errors %.3e %.3e %.3e rates %.3f %.3f\n", integ.c_str(), dt, e[0], e[1], e[2], r1, r2);
  return {r1, r2};
}

}  // namespace

// Time orders on the 1D problem against an RK4 reference at a tiny dt on the same grid (spatial error removed).
TEST(DiffusionTimeIntegrators, Orders1D) {
  auto d = [](const std::string& i, double dt, double t) { return deck1d(i, dt, t); };
  auto ref = run(deck1d("rk4", 0.001, 1.0));
  g_stages = 6;  // stable for dt <= 0.1 here (4 needed at dt = 0.1)
  for (const char* integ : {"rkl2", "cn", "bdf2"}) {
    auto [r1, r2] = rates(d, integ, 0.1, 1.0, ref);
    EXPECT_NEAR(r1, 2.0, 0.25) << integ;
    EXPECT_NEAR(r2, 2.0, 0.2) << integ;
  }
  g_stages = 0;
  auto [b1, b2] = rates(d, "backward_euler", 0.05, 1.0, ref);
  EXPECT_NEAR(b1, 1.0, 0.15);
  EXPECT_NEAR(b2, 1.0, 0.1);
}

TEST(DiffusionTimeIntegrators, Orders2DLinear) {
  auto ref = run(deck2d("rk4", 0.0005, 0.5));
  g_stages = 5;  // 4 needed at dt = 0.05
  for (const char* integ : {"rkl2", "cn", "bdf2"}) {
    auto [r1, r2] = rates(deck2d, integ, 0.05, 0.5, ref);
    EXPECT_NEAR(r1, 2.0, 0.3) << integ;
    EXPECT_NEAR(r2, 2.0, 0.2) << integ;
  }
  g_stages = 0;
  auto [b1, b2] = rates(deck2d, "backward_euler", 0.025, 0.5, ref);
  EXPECT_NEAR(b1, 1.0, 0.15);
  EXPECT_NEAR(b2, 1.0, 0.1);
}

// RKL2 on the nonlinear kernel (eq. 12-13, f = h = u): second order.
TEST(DiffusionTimeIntegrators, Rkl2Order2DNonlinear) {
  auto ref = run(deck2dnl("rk4", 0.01, 2.0));
  auto [r1, r2] = rates(deck2dnl, "rkl2", 0.5, 2.0, ref);
  EXPECT_NEAR(r1, 2.0, 0.25);
  EXPECT_NEAR(r2, 2.0, 0.2);
}

// Each new integrator approaches forward Euler as dt -> 0 (difference O(dt), Euler's error).
TEST(DiffusionTimeIntegrators, AgreeWithEulerAtSmallDt) {
  for (const char* integ : {"rkl2", "cn", "bdf2", "backward_euler"}) {
    double d1 = probe_diff(run(deck1d(integ, 0.004, 0.5)), run(deck1d("euler", 0.004, 0.5)));
    double d2 = probe_diff(run(deck1d(integ, 0.002, 0.5)), run(deck1d("euler", 0.002, 0.5)));
    std::printf("%-15s |u - u_euler| dt 0.004: %.3e, dt 0.002: %.3e\n", integ, d1, d2);
    EXPECT_LT(d1, 2e-4) << integ;
    EXPECT_LT(d2, 0.6 * d1) << integ;
  }
}

// The steady solve equals a long adaptive BDF2 transient (t = 80: the slowest mode has decayed by e^-39).
TEST(DiffusionTimeIntegrators, SteadyMatchesLongTransient1D) {
  const std::string steady_src = "source: 0.3*sin(pi*x) + 0.2\n";
  auto strip = [](std::string s) {  // the manufactured source is replaced by a steady one
    auto p = s.find("source:");
    auto e = s.find('\n', p);
    return s.erase(p, e - p + 1);
  };
  std::string sdeck = strip(deck1d("euler", 1, 0));
  sdeck.replace(sdeck.find("force_dt: true"), 14, "mode: steady");
  auto st = run(sdeck + steady_src);
  std::string tdeck = strip(deck1d("bdf2", 80, 80));
  tdeck.replace(tdeck.find("force_dt: true"), 14, "rtol: 1e-8, atol: 1e-10");
  auto tr2 = run(tdeck + steady_src);
  double d = probe_diff(st, tr2);
  std::printf("steady vs transient(t=80): %.3e, GMRES iterations %d, residual %.2e; transient steps %lld\n", d,
              st["solver"]["krylov_iterations_max"].get<int>(), st["solver"]["steady_relative_residual"].get<double>(),
              tr2["solver"]["accepted_steps"].get<long long>());
  EXPECT_LT(d, 1e-7);
  EXPECT_LT(st["solver"]["krylov_iterations_max"].get<int>(), 30);
  EXPECT_LT(st["solver"]["steady_relative_residual"].get<double>(), 1e-10);
}

// Adaptive BDF2: tighter tolerances give smaller errors, with bounded GMRES iterations per step (this mildly stiff
// 1D problem runs on the explicit RKL2 start throughout; AdaptiveBeatsEulerOnDiscontinuousStart checks the switch).
TEST(DiffusionTimeIntegrators, AdaptiveBdf2ToleranceControlsError) {
  auto ref = run(deck1d("rk4", 0.001, 1.0));
  auto adaptive = [&](double rtol) {
    std::string t = deck1d("bdf2", 1.0, 1.0);
    char tol[96];
    std::snprintf(tol, sizeof tol, "rtol: %g, atol: %g", rtol, rtol * 1e-2);
    t.replace(t.find("force_dt: true"), 14, tol);
    return run(t);
  };
  auto a = adaptive(1e-5), b = adaptive(1e-9);
  double ea = probe_diff(a, ref), eb = probe_diff(b, ref);
  std::printf("adaptive bdf2: rtol 1e-5: err %.3e steps %lld; rtol 1e-9: err %.3e steps %lld (iters max %d)\n", ea,
              a["solver"]["accepted_steps"].get<long long>(), eb, b["solver"]["accepted_steps"].get<long long>(),
              b["solver"]["krylov_iterations_max"].get<int>());
  EXPECT_LT(ea, 5e-4);
  EXPECT_LT(eb, ea / 10);
  EXPECT_GT(b["solver"]["accepted_steps"].get<long long>(), a["solver"]["accepted_steps"].get<long long>());
  EXPECT_LE(b["solver"]["krylov_iterations_max"].get<int>(), 20);
}

namespace {
// The 3D cube example at 24^3 (estimate plans, no fields, without its finite-difference reference), with overrides.
nlohmann::json run_cube(std::vector<std::string> ov) {
  std::string base = std::string(HORIZON_SOURCE_DIR) + "/examples/diffusion-3d-cube-cutout/deck.yaml";
  ov.push_back("discretization.cells=[24,24,24]");
  ov.push_back("discretization.planner=estimate");
  ov.push_back("output.fields=false");
  ov.push_back("output.dir=" + scratch());
  std::ifstream in(base);
  std::string text, line;
  while (std::getline(in, line))
    if (line.rfind("reference:", 0) != 0) text += line + "\n";
  return run(horizon::Deck::from_string(text, "<cube>", ov));
}
}  // namespace

// 3D cube with the cutout (Neumann + Dirichlet fictitious nodes, nearest mirror), coarse: GMRES iterations of
// CN at a large dt stay bounded, and the steady solve equals BDF2 (dt 0.1, L-stable, exact at steady state) run to
// t = 1.5 (decay e^-37 of the slowest mode).
TEST(DiffusionTimeIntegrators, CubeGmresBoundedAndSteady) {
  auto go = run_cube;
  auto cn = go({"time.integrator=cn", "time.dt=0.02", "time.t_final=0.1"});
  auto st = go({"time.mode=steady", "solver.tol=1e-11"});
  // BDF2 with 15 steps of 0.1 to t = 1.5: L-stable, and its fixed point is exactly the steady solution.
  auto tr = go({"time.integrator=bdf2", "time.dt=0.1", "time.t_final=1.5", "solver.tol=1e-11"});
  double d = probe_diff(st, tr);
  std::printf("cube 24^3: CN dt 0.02 GMRES mean %.1f max %d; steady iters %d; |steady - transient| %.3e\n",
              cn["solver"]["krylov_iterations_mean"].get<double>(), cn["solver"]["krylov_iterations_max"].get<int>(),
              st["solver"]["krylov_iterations_max"].get<int>(), d);
  EXPECT_LE(cn["solver"]["krylov_iterations_max"].get<int>(), 40);
  EXPECT_LE(st["solver"]["krylov_iterations_max"].get<int>(), 150);
  EXPECT_LT(d, 1e-6);
}

// solver.preconditioner: the periodic inverse applied to v extended by the constraints' homogeneous map (extended,
// the default) against v extended by 0 (periodic), 24^3 cube: the same solutions to the solver tolerance, and fewer
// GMRES iterations for CN, backward Euler and the steady solve (the Neumann faces' mirror images are in the transform).
TEST(DiffusionTimeIntegrators, ExtendedPreconditionerCutsIterations) {
  struct Case {
    std::vector<std::string> ov;
    double agree;
  };
  const std::vector<Case> cases = {
      {{"time.integrator=cn", "time.dt=0.02", "time.t_final=0.1", "solver.tol=1e-10"}, 1e-7},
      {{"time.integrator=backward_euler", "time.dt=0.05", "time.t_final=0.1", "solver.tol=1e-10"}, 1e-7},
      {{"time.mode=steady", "solver.tol=1e-11"}, 1e-7}};
  for (const Case& c : cases) {
    auto with = [&](const std::string& pc) {
      std::vector<std::string> ov = c.ov;
      ov.push_back("solver.preconditioner=" + pc);
      return run_cube(ov);
    };
    const nlohmann::json e = with("extended"), p = with("periodic");
    const long long ie = e["solver"]["krylov_iterations_total"].get<long long>();
    const long long ip = p["solver"]["krylov_iterations_total"].get<long long>();
    const double d = probe_diff(e, p);
    std::printf("%-32s GMRES iterations extended %lld, periodic %lld; probes differ by %.2e\n", c.ov[0].c_str(), ie, ip,
                d);
    EXPECT_LT(d, c.agree) << c.ov[0];
    EXPECT_LT(double(ie), 0.9 * double(ip)) << c.ov[0];
  }
}

// precision: float through the EC system (24^3 cube): fixed-step RKL2 with every stage in float, and adaptive BDF2
// (double explicit start, float GMRES solves) agree with double to far below the integrators' own time error, and
// float adaptive BDF2 takes about the same steps and FFT pairs as double (the float noise does not reach its error
// control; with float stages in its start it would: 64^3, 591 instead of 152 steps).
TEST(DiffusionTimeIntegrators, FloatEcIntegratorsMatchDouble) {
  auto pairs = [](const nlohmann::json& r) {
    const auto& s = r["solver"];
    return r["operator_applies"].get<long long>() + s.value("krylov_iterations_total", 0LL) + s.value("linear_solves", 0LL);
  };
  const std::vector<std::string> rk{"time.integrator=rkl2", "time.dt=2e-3", "time.t_final=0.1"};
  auto rd = run_cube(rk), rf = run_cube([&] { auto v = rk; v.push_back("precision=float"); return v; }());
  const std::vector<std::string> bd{"time.integrator=bdf2", "time.dt=0.05", "time.rtol=5e-4", "time.atol=5e-6",
                                    "time.t_final=0.5"};
  auto bdd = run_cube(bd), bdf = run_cube([&] { auto v = bd; v.push_back("precision=float"); return v; }());
  const double er = probe_diff(rd, rf), eb = probe_diff(bdd, bdf);
  std::printf("float vs double, 24^3 cube: rkl2 dt 2e-3 %.3e; adaptive bdf2 %.3e (%lld vs %lld FFT pairs, %lld vs %lld "
              "steps, %lld of %lld applies in double)\n", er, eb, pairs(bdf), pairs(bdd),
              bdf["solver"]["accepted_steps"].get<long long>(), bdd["solver"]["accepted_steps"].get<long long>(),
              bdf["step_cost"]["operator_applies_double"].get<long long>(), bdf["operator_applies"].get<long long>());
  EXPECT_EQ(rf["precision"], "float");
  EXPECT_EQ(bdf["precision"], "float");
  EXPECT_GT(er, 0.0);  // the float path ran
  EXPECT_LE(er, 1e-5);
  EXPECT_GT(eb, 0.0);
  EXPECT_LE(eb, 5e-5);
  EXPECT_EQ(rf["step_cost"]["operator_applies_double"].get<long long>(), 0);
  EXPECT_GT(bdf["step_cost"]["operator_applies_double"].get<long long>(), 0);
  EXPECT_LT(bdf["step_cost"]["operator_applies_double"].get<long long>(), bdf["operator_applies"].get<long long>());
  EXPECT_LE(double(pairs(bdf)), 1.1 * double(pairs(bdd)));
}

TEST(DiffusionTimeIntegrators, DeckErrors) {
  auto err = [](const std::string& text) {
    try {
      (void)horizon::registry::make_problem(horizon::Deck::from_string(text));
    } catch (const horizon::InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  std::string nl = deck2dnl("cn", 0.1, 1.0);
  EXPECT_NE(err(nl).find("linear operator"), std::string::npos) << err(nl);
  std::string r = deck1d("cn", 0.1, 1.0);  // cn has no adaptive mode
  r.replace(r.find("force_dt: true"), 14, "rtol: 1e-4");
  EXPECT_NE(err(r).find("bdf2"), std::string::npos) << err(r);
  std::string a = deck1d("cn", 0.1, 1.0);
  a.replace(a.find("dt: 0.100000"), 12, "dt: auto");
  EXPECT_NE(err(a).find("needs a step time.dt"), std::string::npos) << err(a);
  EXPECT_NE(err(deck1d("cn", 0.1, 1.0, "constraint: {method: vp, penalty: 0.01}\n")).find("ec only"), std::string::npos);
  // Adaptive rkl2 is accepted from a deck; its stage count is then chosen per step, so time.stages is refused.
  std::string k = deck1d("rkl2", 0.1, 1.0);
  k.replace(k.find("force_dt: true"), 14, "rtol: 1e-4");
  EXPECT_EQ(err(k), "");
  std::string ks = k;
  ks.replace(ks.find("rtol: 1e-4"), 10, "rtol: 1e-4, stages: 5");
  EXPECT_NE(err(ks).find("fixed-step rkl2"), std::string::npos) << err(ks);
  // precision: float with the EC integrators: fixed-step rkl2 and adaptive bdf2 only.
  std::string fk = k;
  fk += "precision: float\n";
  EXPECT_NE(err(fk).find("precision: float with adaptive rkl2"), std::string::npos) << err(fk);
  EXPECT_EQ(err(deck1d("rkl2", 0.1, 1.0) + "precision: float\n"), "");
  std::string fb = deck1d("bdf2", 0.1, 1.0);
  fb.replace(fb.find("force_dt: true"), 14, "rtol: 1e-4");
  EXPECT_EQ(err(fb + "precision: float\n"), "");
  for (const char* i : {"cn", "backward_euler", "bdf2"})
    EXPECT_NE(err(deck1d(i, 0.1, 1.0) + "precision: float\n").find("not for cn, backward_euler, fixed-step bdf2"),
              std::string::npos) << i;
  std::string pc = deck1d("cn", 0.1, 1.0);
  pc.replace(pc.find("solver: {tol: 1e-12}"), 20, "solver: {tol: 1e-12, preconditioner: mirror}");
  const std::string pe = err(pc);
  EXPECT_NE(pe.find("solver.preconditioner"), std::string::npos) << pe;
  EXPECT_NE(pe.find("extended"), std::string::npos) << pe;
}

// ---------------------------------------------------------------------------------------------------------------
// Library-level tests of the solvers (no deck): GMRES workspace, adaptive RKL2.

namespace {

using namespace horizon::diffusion;
namespace ht = horizon::testing;

// Omega values of u, in Domain::omega order.
std::vector<double> omega_values(const Domain& d, const double* u) {
  std::vector<double> x;
  x.reserve(d.omega.size());
  for (std::int64_t n : d.omega) x.push_back(u[n]);
  return x;
}

struct ApiRun {
  std::vector<std::vector<double>> omega;  // after each macro step
  nlohmann::json report;                   // the stepper's report plus accepted/rejected steps, dt range, applies
};

// Runs case c for `steps` macro steps of `dt`, driving the stepper as the run loop does (adaptive steps land on the
// macro boundaries): the integrator of cfg (cfg.integrator set), else the case's own (its explicit Euler/RK4).
ApiRun run_api(ht::DeviceCase c, IntegratorConfig cfg, double dt, int steps) {
  DiffusionSpec& spec = c.spec;
  if (!cfg.integrator.empty()) spec.time.integrator = cfg.integrator;
  IntegratorConfig full = integrator_config(spec);
  full.dt = dt;
  if (!cfg.integrator.empty()) {
    full.adaptive = cfg.adaptive;
    full.rtol = cfg.rtol;
    full.atol = cfg.atol;
    full.stages = cfg.stages;
  }
  full.fused = false;
  const Grid& g = spec.grid;
  DiffusionSystem sys(spec, horizon::engine::make_serial_decomposition(g), 1);
  auto st = make_stepper(sys, full);
  const Domain& d = sys.domain();
  AlignedBuffer u(g.padded_size());
  std::vector<double> tmp(std::size_t(g.padded_size()), 0.0);
  NodeFunction(spec.initial, g, spec.delta, spec.nu, 1).evaluate(nullptr, 0.0, tmp.data());
  for (std::int64_t n : d.omega) u[n] = tmp[std::size_t(n)];
  st->start(u.data(), 0.0);
  ApiRun r;
  long long accepted = 0;
  double dt_min = INFINITY, dt_max = 0, t = 0;
  for (int n = 0; n < steps; ++n) {
    const double t_stop = double(n + 1) * dt;
    if (!full.adaptive) {
      double h = dt, tt = double(n) * dt;
      st->step(u.data(), tt, h);
      t = t_stop;
      ++accepted;
      dt_min = std::min(dt_min, dt);
      dt_max = std::max(dt_max, dt);
    } else {
      while (t < t_stop) {
        const double t0 = t;
        double h = t_stop - t;
        st->step(u.data(), t, h);
        if (t_stop - t <= 1e-12 * dt) t = t_stop;
        ++accepted;
        dt_min = std::min(dt_min, t - t0);
        dt_max = std::max(dt_max, t - t0);
      }
    }
    st->sync(u.data(), t);
    r.omega.push_back(omega_values(d, u.data()));
  }
  r.report = st->report();
  r.report["accepted_steps"] = accepted;
  r.report["rejected_steps"] = st->counts().rejected;
  r.report["operator_applies"] = st->counts().operator_applies;
  r.report["dt_min"] = dt_min;
  r.report["dt_max"] = dt_max;
  return r;
}

// The case's own integrator (run_api: an empty cfg.integrator).
IntegratorConfig own_method() {
  IntegratorConfig c;
  c.integrator.clear();
  return c;
}

double max_diff(const std::vector<double>& a, const std::vector<double>& b) {
  double m = 0;
  for (std::size_t i = 0; i < a.size(); ++i) m = std::max(m, std::abs(a[i] - b[i]));
  return a.size() == b.size() ? m : INFINITY;
}

// Nonsymmetric tridiagonal test matrix (convection-diffusion like), diagonally dominant.
void tridiag(const double* x, double* y, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i)
    y[i] = 2.3 * x[i] - (i > 0 ? 1.4 * x[i - 1] : 0.0) - (i + 1 < n ? 0.6 * x[i + 1] : 0.0);
}

}  // namespace

// GMRES keeps its Krylov basis between solves (no per-solve allocation of restart + 1 vectors), the returned
// residual is the true one, and initial_factor stops at a relative reduction of the initial residual.
TEST(DiffusionTimeIntegrators, GmresPersistentWorkspace) {
  const std::size_t n = 400;
  LinearMap A = [&](const double* x, double* y) { tridiag(x, y, n); };
  LinearMap M = [&](const double* v, double* z) {
    for (std::size_t i = 0; i < n; ++i) z[i] = v[i] / 2.3;
  };
  KrylovSettings s;
  s.tol = 1e-10;
  s.restart = 8;  // forces restarts
  Gmres solver(n, s, 1);
  EXPECT_EQ(solver.workspace_size(), 0u);  // allocated on first use
  std::vector<double> b(n), x(n, 0.0), r(n);
  for (std::size_t i = 0; i < n; ++i) b[i] = std::sin(0.1 * double(i)) + 0.5;
  KrylovResult k1 = solver.solve(A, M, b.data(), x.data());
  ASSERT_TRUE(k1.converged);
  EXPECT_GT(k1.iterations, s.restart);
  const std::size_t w1 = solver.workspace_size();
  EXPECT_LE(w1, (std::size_t(s.restart) + 2) * n);
  tridiag(x.data(), r.data(), n);
  double rn = 0, bn = 0;
  for (std::size_t i = 0; i < n; ++i) {
    rn += (b[i] - r[i]) * (b[i] - r[i]);
    bn += b[i] * b[i];
  }
  EXPECT_LE(std::sqrt(rn / bn), 1.5e-10);
  EXPECT_NEAR(std::sqrt(rn / bn), k1.relative_residual, 1e-12);
  // A second solve (new right-hand side, previous solution as guess) reuses the same workspace.
  for (std::size_t i = 0; i < n; ++i) b[i] = std::cos(0.05 * double(i));
  KrylovResult k2 = solver.solve(A, M, b.data(), x.data());
  ASSERT_TRUE(k2.converged);
  EXPECT_EQ(solver.workspace_size(), w1);
  // initial_factor: from x = 0 (r0 = b) stop once ||r|| <= 1e-3 ||b||, in fewer iterations than to 1e-10.
  std::fill(x.begin(), x.end(), 0.0);
  KrylovResult k3 = solver.solve(A, M, b.data(), x.data(), 1e-14, 1e-3);
  EXPECT_TRUE(k3.converged);
  EXPECT_LE(k3.relative_residual, 1e-3);
  EXPECT_LT(k3.iterations, k2.iterations + k1.iterations);
  // The one-shot wrapper gives the same answer.
  std::vector<double> x2(n, 0.0), x3(n, 0.0);
  (void)solver.solve(A, M, b.data(), x2.data());
  (void)gmres(n, A, M, b.data(), x3.data(), s, 1);
  EXPECT_LT(max_diff(x2, x3), 1e-14);
}

// Adaptive RKL2 (1D, time-dependent Dirichlet data, Neumann face, time-dependent source): tighter tolerances give
// smaller errors against RK4 at a small step, with more and smaller steps; each step uses the stages its h needs.
TEST(DiffusionTimeIntegrators, AdaptiveRkl2ToleranceControlsError) {
  ht::DeviceCase c = ht::case_1d("rk4", ConstraintMethod::ec);
  const double T = 1.0;
  const int rk4_steps = int(std::ceil(T / (0.5 * 2.785 / c.spec.time.rate)));
  const auto ref = run_api(c, own_method(), T / rk4_steps, rk4_steps).omega.back();
  auto adaptive = [&](double rtol) {
    IntegratorConfig cfg;
    cfg.integrator = "rkl2";
    cfg.adaptive = true;
    cfg.rtol = rtol;
    cfg.atol = rtol * 1e-2;
    return run_api(c, cfg, 0.25, 4);
  };
  auto a = adaptive(1e-4), b = adaptive(1e-7);
  const double ea = max_diff(a.omega.back(), ref), eb = max_diff(b.omega.back(), ref);
  std::printf("adaptive rkl2: rtol 1e-4: err %.3e, %lld steps (%lld rejected), mean stages %.2f; rtol 1e-7: err %.3e, "
              "%lld steps, dt %.2e..%.2e\n", ea, a.report["accepted_steps"].get<long long>(),
              a.report["rejected_steps"].get<long long>(), a.report["rkl2_stages_mean"].get<double>(), eb,
              b.report["accepted_steps"].get<long long>(), b.report["dt_min"].get<double>(), b.report["dt_max"].get<double>());
  EXPECT_LT(ea, 2e-3);
  EXPECT_LT(eb, ea / 20);
  EXPECT_GT(b.report["accepted_steps"].get<long long>(), 2 * a.report["accepted_steps"].get<long long>());
  EXPECT_LT(b.report["dt_min"].get<double>(), b.report["dt_max"].get<double>());
  EXPECT_LE(b.report["rkl2_stages"].get<int>(), horizon::diffusion::rkl2_stages(c.spec.time.rate, 0.25, 0.9));
  // operator applies = stages of accepted and rejected steps + one F(y0) at the start (FSAL)
  EXPECT_GE(a.report["operator_applies"].get<long long>(),
            (long long)std::llround(a.report["rkl2_stages_mean"].get<double>() * a.report["accepted_steps"].get<double>()));
}

// The cube's discontinuous start (u = 0 inside, u = 1 on the top face; 24^3 with a cutout, nearest mirror): adaptive
// RKL2 and adaptive BDF2 at t = 0.05, 0.1 are at least as accurate as forward Euler at 0.4 of its limit (the
// paper's dt ratio) against the Richardson-extrapolated Euler reference (max over Omega), with at least 3x fewer
// operator applies.
TEST(DiffusionTimeIntegrators, AdaptiveBeatsEulerOnDiscontinuousStart) {
  ht::DeviceCase c = ht::case_3d("euler", 24);
  c.spec.initial = ht::node_expr("0");
  const double rate = c.spec.time.rate;
  const double T = 0.05;
  const int ne = int(std::ceil(T / (0.4 * 2.0 / rate)));
  auto e1 = run_api(c, own_method(), T / ne, 2 * ne), e4 = run_api(c, own_method(), T / (4 * ne), 8 * ne);
  std::vector<std::vector<double>> ref(2);
  for (int m = 0; m < 2; ++m) {
    const auto& a = e4.omega[std::size_t(4 * ne * (m + 1) - 1)];
    const auto& b = e1.omega[std::size_t(ne * (m + 1) - 1)];
    for (std::size_t i = 0; i < a.size(); ++i) ref[std::size_t(m)].push_back((4 * a[i] - b[i]) / 3);
  }
  auto err_at = [&](const std::vector<std::vector<double>>& om, int per) {
    return std::max(max_diff(om[std::size_t(per - 1)], ref[0]), max_diff(om[std::size_t(2 * per - 1)], ref[1]));
  };
  const double ee = err_at(e1.omega, ne);
  for (const char* integ : {"rkl2", "bdf2"}) {
    IntegratorConfig cfg;
    cfg.integrator = integ;
    cfg.adaptive = true;
    cfg.rtol = 5e-4;
    cfg.atol = cfg.rtol * 1e-2;
    auto a = run_api(c, cfg, T, 2);
    const double ea = err_at(a.omega, 1);
    const auto& R = a.report;
    const long long applies = R["operator_applies"].get<long long>();
    // FFT pairs: operator applies + one preconditioner apply per GMRES iteration and per solve
    const long long ffts = applies + (R.contains("krylov_iterations_total") ? R["krylov_iterations_total"].get<long long>() +
                                                                                 R["linear_solves"].get<long long>() : 0);
    std::printf("24^3 cube start: euler %d steps err %.3e; %s adaptive: err %.3e, %lld applies, %lld FFT pairs, %lld steps\n",
                2 * ne, ee, integ, ea, applies, ffts, R["accepted_steps"].get<long long>());
    EXPECT_LE(ea, ee) << integ;
    EXPECT_LT(ffts, 2 * ne / 3) << integ;
    if (std::string(integ) == "bdf2") {  // explicit RKL2 start, then BDF2 once a step needs more than 20 stages
      const auto L = run_api(c, cfg, T, 10).report;  // to t = 0.5
      const long long ns = L["rkl2_start_steps"].get<long long>();
      std::printf("  to t = 0.5: %lld RKL2 start steps of %lld, %lld GMRES iterations\n", ns,
                  L["accepted_steps"].get<long long>(), L["krylov_iterations_total"].get<long long>());
      EXPECT_GT(ns, 0);
      EXPECT_LT(ns, L["accepted_steps"].get<long long>());
      EXPECT_GT(L["krylov_iterations_total"].get<long long>(), 0);
    }
  }
}
