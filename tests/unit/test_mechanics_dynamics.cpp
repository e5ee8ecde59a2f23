// Dynamics: single-mode waves against the dispersion relation (lattice symbol and continuum integral) in 1D and 3D, velocity
// Verlet's shadow energy conserved to round-off, the stability limit of the discrete symbol, and a running mode-I crack
// whose dissipated energy is compared with G0 times the crack area.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

#include "horizon/core/deck.hpp"
#include "horizon/core/output.hpp"
#include "horizon/mechanics/model.hpp"
#include "support/run_deck.hpp"

namespace {

using namespace horizon;
using namespace horizon::mechanics;

std::string fmt_k(double k) {
  char b[64];
  std::snprintf(b, sizeof b, "%.17g", k);
  return b;
}

// Continuum dispersion: rho omega^2 = c int omega(xi) xi_i^2/|xi|^2 (1 - cos k xi_1) dV over the ball (omega = 1/|xi|),
// by composite Simpson rules (i = 0 longitudinal, i = 1 transverse). 1D: c int_{-delta}^{delta} (1 - cos k xi)/|xi| dxi.
double continuum_omega2(int dim, int i, double c, double delta, double k, double rho) {
  const int N = 2000;
  auto simpson = [&](auto&& f, double a, double b) {
    const double h = (b - a) / N;
    double s = f(a) + f(b);
    for (int q = 1; q < N; ++q) s += f(a + q * h) * (q % 2 ? 4 : 2);
    return s * h / 3;
  };
  if (dim == 1) return c * 2 * simpson([&](double x) { return x == 0 ? 0.0 : (1 - std::cos(k * x)) / x; }, 0, delta) / rho;
  // 3D: int_0^delta r dr int_0^pi sin(t) dt 2 pi n_i^2 (1 - cos(k r cos t)), n_0 = cos t, n_1^2 averaged = sin^2 t / 2.
  auto inner = [&](double r) {
    return simpson([&](double t) {
      const double n2 = i == 0 ? std::cos(t) * std::cos(t) : 0.5 * std::sin(t) * std::sin(t);
      return std::sin(t) * n2 * (1 - std::cos(k * r * std::cos(t)));
    }, 0, std::numbers::pi);
  };
  return c * 2 * std::numbers::pi * simpson([&](double r) { return r * inner(r); }, 0, delta) / rho;
}

struct WaveResult {
  double lattice_err, continuum_rel, omega_run;
};

// A single mode u = A cos(k x) e_comp on a periodic cell, run for `steps` Verlet steps; the displacement at x = 0 follows
// A cos(omega_h t) with cos(omega_h dt) = 1 - (omega dt)^2 / 2 (Verlet's exact discrete solution for one mode).
WaveResult wave(int dim, int comp, int cells, int steps) {
  const double L = 1.0, delta = 0.1, A = 1e-3;
  const double k = 2 * std::numbers::pi * 3 / L;
  const std::string lo = dim == 1 ? "[0]" : "[0, 0, 0]", hi = dim == 1 ? "[1]" : "[1, 0.25, 0.25]";
  std::string cl = "[";
  cl += std::to_string(cells);
  if (dim == 3) {
    cl += ", ";
    cl += std::to_string(cells / 4);
    cl += ", ";
    cl += std::to_string(cells / 4);
  }
  cl += "]";
  std::string init = dim == 1 ? "[\"1e-3*cos(" + fmt_k(k) + "*x)\"]" : "";
  if (dim == 3) {
    std::string e[3] = {"0", "0", "0"};
    e[comp] = "\"1e-3*cos(" + fmt_k(k) + "*x)\"";
    init = "[" + e[0] + ", " + e[1] + ", " + e[2] + "]";
  }
  const std::string text = std::string("problem: mechanics\nhorizon: 0.1\nmaterial: {E: 1.0, rho: 1.0, normalize: continuum") +
                           (dim == 1 ? ", quadrature: trapezoid" : "") + "}\n"
                           "domain: {omega: {lo: " + lo + ", hi: " + hi + "}, periodic: true}\n"
                           "discretization: {cells: " + cl + ", planner: estimate}\n"
                           "initial: {u: " + init + "}\n"
                           "time: {t_final: 1, dt: auto, safety: 0.5}\noutput: {fields: false}\n";
  Deck d = Deck::from_string(text);
  MechanicsSpec s = read_spec(d.root());
  Model model(s, 1);
  model.start();
  // Lattice omega^2 = (1/rho) sum C_ii (1 - cos k xi_1) dV = (1/rho) (C_ii_hat(0) - C_ii_hat(k)).
  const auto& sym = model.system().op().symbol(comp, comp);
  const Grid& g = s.grid;
  const double N = double(g.nodes());
  const std::int64_t kk = 3;  // mode index along x
  const double om2 = N * (sym[0] - sym[std::size_t(kk)]) / s.material.rho;
  const double dt = s.time.dt;
  const double wh = std::acos(1 - om2 * dt * dt / 2) / dt;
  double t = 0, err = 0;
  for (int n = 0; n < steps; ++n) {
    double h = dt;
    model.step(t, h);
    const double u0 = model.state().u[std::size_t(comp)][0];
    err = std::max(err, std::abs(u0 - A * std::cos(wh * t)) / A);
  }
  const double oc = continuum_omega2(dim, comp, s.k.c, delta, k, s.material.rho);
  (void)L;
  return {err, std::abs(std::sqrt(om2) - std::sqrt(oc)) / std::sqrt(oc), std::sqrt(om2)};
}

}  // namespace

TEST(MechanicsDynamics, Dispersion1D) {
  const auto r = wave(1, 0, 400, 300);
  EXPECT_LT(r.lattice_err, 1e-9) << "the run follows the lattice dispersion relation";
  EXPECT_LT(r.continuum_rel, 1e-3) << "lattice vs continuum omega(k) (trapezoidal rule)";
  std::printf("1D: run vs lattice omega %.2e; lattice vs continuum omega(k) %.2e (omega = %.6g)\n", r.lattice_err,
              r.continuum_rel, r.omega_run);
}

TEST(MechanicsDynamics, Dispersion3DLongitudinalAndTransverse) {
  for (int comp : {0, 1}) {
    const auto r = wave(3, comp, 64, 120);
    EXPECT_LT(r.lattice_err, 1e-9) << comp;
    EXPECT_LT(r.continuum_rel, 0.05) << comp;
    std::printf("3D %s: run vs lattice omega %.2e; lattice vs continuum omega(k) %.3e (omega = %.6g)\n",
                comp == 0 ? "longitudinal" : "transverse", r.lattice_err, r.continuum_rel, r.omega_run);
  }
}

namespace {

MechanicsSpec spec_text(const std::string& text) {
  Deck d = Deck::from_string(text);
  return read_spec(d.root());
}

// A free 2D plate (all faces free: bonds cut at the surface), state-based, with an initial velocity field; `cells`,
// `time` and `output` as YAML flow text.
std::string free_plate(const std::string& cells, const std::string& time, const std::string& output) {
  return "problem: mechanics\nhorizon: 0.06\nmaterial: {model: state_based, E: 3.0, nu: 0.2, rho: 2.0}\n"
         "domain: {omega: {lo: [0, 0], hi: [1, 0.6]}}\ndiscretization: {cells: " + cells + ", planner: estimate}\n"
         "initial: {v: [\"sin(3*x)*y\", \"cos(2*y)*x^2\"]}\ntime: " + time + "\noutput: " + output + "\n";
}

}  // namespace

TEST(MechanicsDynamics, VerletShadowEnergyIsConservedToRoundOff) {
  MechanicsSpec s = spec_text(free_plate("[60, 40]", "{t_final: 1, safety: 0.8}", "{fields: false}"));
  Model model(s, 1);
  model.start();
  const double e0 = model.state().kinetic + model.state().elastic;
  const double h0 = model.state().shadow;
  double t = 0, max_shadow = 0, max_energy = 0;
  const int steps = 400;
  for (int n = 0; n < steps; ++n) {
    double dt = s.time.dt;
    model.step(t, dt);
    const State& st = model.state();
    max_shadow = std::max(max_shadow, std::abs(st.shadow - h0) / e0);
    max_energy = std::max(max_energy, std::abs(st.kinetic + st.elastic - e0) / e0);
  }
  // Round-off: each step's rounding of K u (relative eps |K| |u|) against the energy of a smooth field (omega_max/omega)^2
  // eps smaller: ~1e-16 x 400 x 500 here.
  EXPECT_LT(max_shadow, 1e-9) << "Verlet's modified energy K + U - dt^2/(8 rho) |f|^2";
  EXPECT_LT(max_energy, 0.05) << "K + U oscillates by O((omega dt)^2), bounded";
  EXPECT_GT(max_energy, 1e-8) << "K + U itself is not exactly conserved by Verlet";
  std::printf("Verlet %d steps (dt = 0.8 dt_limit): |dH_shadow|/E0 = %.2e, |d(K+U)|/E0 = %.2e\n", steps, max_shadow, max_energy);
}

TEST(MechanicsDynamics, StabilityLimitOfTheDiscreteSymbol) {
  // Just below the limit the free plate stays bounded; just above it blows up (the symbol's top mode grows).
  for (double factor : {0.98, 1.05}) {
    const std::string text =
        "problem: mechanics\nhorizon: 0.1\nmaterial: {E: 1.0, rho: 1.0, plane: strain}\n"
        "domain: {omega: {lo: [0, 0], hi: [1, 1]}, periodic: true}\ndiscretization: {cells: [32, 32], planner: estimate}\n"
        "initial: {u: [\"1e-3*sin(2*pi*x)*cos(2*pi*y) + 1e-9*sin(1e3*x*y)\", \"1e-9*cos(99*x*y)\"]}\n"
        "time: {t_final: 1}\noutput: {fields: false}\n";
    MechanicsSpec s = spec_text(text);
    Model model(s, 1);
    model.start();
    double t = 0, umax = 0;
    for (int n = 0; n < 600; ++n) {
      double dt = factor * s.time.dt_limit;
      model.step(t, dt);
    }
    for (std::int64_t q : model.system().domain().omega) umax = std::max(umax, std::abs(model.state().u[0][q]));
    if (factor < 1) EXPECT_LT(umax, 1e-2) << "below the limit";
    else EXPECT_GT(umax, 1.0) << "above the limit";
  }
}

TEST(MechanicsDynamics, ModeICrackDissipatesAboutG0TimesArea) {
  // A free glass strip (2D plane stress, per unit thickness) pre-strained along y with a pre-crack on its mid-line: the
  // crack runs and branches; the ledger closes and the dissipated energy is G0 times the crack length to within the
  // node criterion's discretisation (measured 1.46 at m = 3: nodes within the band around the crack fail too).
  const std::string text =
      "problem: mechanics\nhorizon: 0.0006\nmaterial: {model: bond_based, E: 72e9, rho: 2440, G0: 3.8, plane: stress, "
      "normalize: continuum}\ndomain:\n  omega: {lo: [0, 0], hi: [0.04, 0.01]}\n"
      "  precracks: [{lo: [-1, 0.0049], hi: [0.01, 0.0051]}]\n"
      "initial: {u: [0, \"1.5e-4*(y - 0.005)\"]}\ndiscretization: {cells: [207, 57], planner: estimate}\n"
      "time: {t_final: 12e-6}\noutput: {fields: false}\n";
  MechanicsSpec s = spec_text(text);
  Model model(s, 1);
  model.start();
  double t = 0;
  while (t < s.time.t_final * (1 - 1e-12)) {
    double dt = std::min(s.time.dt, s.time.t_final - t);
    model.step(t, dt);
  }
  const nlohmann::json j = model.summary(t);
  const double frac = j["energy"]["fracture"], total = j["energy"]["total"], e0 = j["energy"]["initial"];
  const double length = j["crack_length"];
  EXPECT_GT(double(j["crack_growth"]), 0.01) << "the crack runs";
  EXPECT_LT(std::abs(total - e0), 0.03 * e0) << "kinetic + elastic + fracture = the initial energy";
  EXPECT_GT(frac / (3.8 * length), 1.0);
  EXPECT_LT(frac / (3.8 * length), 2.0);
  std::printf("mode-I strip: crack length %.4g m (branching at x = %s), E_frac = %.4g J/m, G0 L = %.4g J/m, ratio %.3f; "
              "ledger (total - E0)/E0 = %.2e\n", length, j["branching_position"].dump().c_str(), frac, 3.8 * length,
              frac / (3.8 * length), (total - e0) / e0);
}

TEST(MechanicsDynamics, CheckpointWritesTheEnergyHistoryThroughItsStep) {
  // A run killed after a checkpoint must find the energy rows of every step up to it on disk (restart in place then
  // keeps them): the model writes energy_history.csv with each checkpoint, not only at outputs.
  MechanicsSpec s = spec_text(free_plate("[30, 20]", "{t_final: 1}", "{fields: false, energy_every: 1}"));
  const auto dir = horizon::testing::fresh_dir("mech-history");
  OutputDir out(dir, false);
  Model model(s, 1, &out);
  model.start();
  double t = 0;
  for (int n = 1; n <= 7; ++n) {
    double dt = s.time.dt;
    model.step(t, dt);
    EXPECT_TRUE(model.after_step(n, t).empty());
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "energy_history.csv")) << "no output yet";
  (void)model.checkpoint(t);
  std::ifstream in(dir / "energy_history.csv");
  std::string line;
  std::vector<int> steps;
  std::getline(in, line);
  EXPECT_EQ(line.rfind("step,t,kinetic,elastic", 0), 0u) << line;
  while (std::getline(in, line)) steps.push_back(std::stoi(line.substr(0, line.find(','))));
  EXPECT_EQ(steps, (std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7}));
  std::filesystem::remove_all(dir);
}
