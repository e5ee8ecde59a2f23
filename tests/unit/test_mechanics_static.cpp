// The static solve's alternatives: adaptive dynamic relaxation against GMRES, and quasi-static fracture by load stepping
// (time.integrator: static with material.G0): break-and-resolve at each load.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "horizon/core/deck.hpp"
#include "support/run_deck.hpp"

namespace {

using namespace horizon;

// A 2D glass strip (plane stress, per unit thickness) with a pre-crack from the left edge along its mid-line, held on
// y- and pulled on y+ by u_y = a t, loaded in steps of time.dt up to t_final.
std::string strip(const std::string& g0, double t_final, double dt, const std::string& solver = "",
                  double a = 4e-6) {
  char buf[1200];
  std::snprintf(buf, sizeof buf,
                "problem: mechanics\nhorizon: 0.00075\nmaterial: {model: bond_based, E: 72e9, rho: 2440, plane: stress%s}\n"
                "domain:\n  omega: {lo: [0, 0], hi: [0.02, 0.01]}\n  precracks: [{lo: [-1, 0.0049], hi: [0.005, 0.0051]}]\n"
                "boundary:\n  y-: {type: displacement, value: [0, 0]}\n  y+: {type: displacement, value: [0, \"%.17g*t\"]}\n"
                "discretization: {cells: [80, 40], planner: estimate}\ntime: {integrator: static, t_final: %.17g, dt: %.17g}\n"
                "solver: {tol: 1e-10, restart: 100%s}\nfracture: {crack_axis: x}\noutput: {fields: false}\n",
                g0.c_str(), a, t_final, dt, solver.c_str());
  return buf;
}

nlohmann::json run(const std::string& text, const std::string& tag) {
  return horizon::testing::run_deck(Deck::from_string(text), horizon::testing::fresh_dir(tag));
}

}  // namespace

// Below the breaking load nothing breaks and the solution is the fracture-free one: the same solves, the same energy.
TEST(MechanicsStaticFracture, BelowTheBreakingLoadItIsTheElasticSolve) {
  const auto frac = run(strip(", G0: 3.8", 0.1, 0.1), "static-frac-low");
  const auto elastic = run(strip("", 0.1, 0.1), "static-elastic-low");
  EXPECT_EQ(int(frac["broken_nodes"]), 0);
  EXPECT_EQ(int(frac["solver"]["fracture_rounds"]), 0);
  const double ef = frac["energy"]["elastic"], ee = elastic["energy"]["elastic"];
  EXPECT_GT(ee, 0.0);
  EXPECT_LT(std::abs(ef - ee), 1e-12 * ee) << ef << " vs " << ee;
  EXPECT_EQ(frac["energy"]["fracture"], 0.0);
}

// Under fixed grips an edge crack in a strip runs through once it starts (the energy release rate does not fall as it
// grows): loaded in two steps, nothing breaks at the first (half the load), the crack runs from x = 0.005 to the far
// edge at the second, in break-and-resolve rounds at that load. The ledger: the energy released at that load (the
// dissipated energy of a quasi-static model) plus what the separated halves still hold equals the elastic energy of
// the same strip without fracture at that load (to the solver tolerance); it exceeds G0 times the new crack length,
// the least a crack of that length costs, and no step hit fracture.max_rounds.
TEST(MechanicsStaticFracture, UnderFixedGripsTheCrackRunsThroughAndTheLedgerCloses) {
  const auto frac = run(strip(", G0: 3.8", 0.45, 0.225), "static-frac");
  const auto elastic = run(strip("", 0.45, 0.45), "static-elastic");
  const double e_frac = frac["energy"]["fracture"], growth = frac["crack_growth"];
  const double el = frac["energy"]["elastic"], el0 = elastic["energy"]["elastic"];
  EXPECT_GT(int(frac["broken_nodes"]), 0);
  EXPECT_GT(growth, 0.0145) << "the crack runs from x = 0.005 to the right edge (0.02)";
  EXPECT_LT(el, 1e-3 * el0) << "separated halves: " << el << " vs uncracked " << el0;
  EXPECT_LT(std::abs(e_frac + el - el0), 1e-8 * el0) << e_frac << " + " << el << " vs " << el0;
  EXPECT_GT(e_frac, 3.8 * growth);
  EXPECT_GT(int(frac["solver"]["fracture_rounds"]), 1);
  EXPECT_EQ(int(frac["solver"]["fracture_rounds_capped"]), 0);
  EXPECT_TRUE(bool(frac["solver"]["converged"]));
  std::printf("static strip: %d broken nodes in %d re-solves, crack growth %.4g m, E_frac = %.6g J/m (G0 x growth = "
              "%.4g J/m, ratio %.2f: the excess of an unstable run), halves %.3g J/m; E_frac + halves - uncracked "
              "= %.2e relative\n", int(frac["broken_nodes"]), int(frac["solver"]["fracture_rounds"]), growth, e_frac,
              3.8 * growth, e_frac / (3.8 * growth), el, (e_frac + el - el0) / el0);
}

// solver.method: adr (the fallback without a Krylov basis) solves the same discrete system as GMRES: the plate with a
// hole (Kirsch, examples/mechanics-plate-hole-static) at 42 x 42 gives the same elastic energy and the same error
// against the exact solution, to the solve tolerance.
TEST(MechanicsStatic, AdaptiveDynamicRelaxationMatchesGmres) {
  auto run_with = [&](std::vector<std::string> extra) {
    extra.push_back("discretization.cells=[42,42]");
    extra.push_back("output.fields=false");
    return horizon::testing::run_example("mechanics-plate-hole-static/deck.yaml", extra);
  };
  const auto g = run_with({"solver.tol=1e-12"});
  const auto a = run_with({"solver.method=adr", "solver.tol=1e-9", "solver.max_iterations=200000"});
  EXPECT_EQ(a["solver"]["method"], "adaptive dynamic relaxation");
  EXPECT_TRUE(bool(a["solver"]["converged"]));
  EXPECT_LE(double(a["solver"]["relative_residual"]), 1e-9);
  const double eg = g["energy"]["elastic"], ea = a["energy"]["elastic"];
  const double errg = g["max_relative_error"], erra = a["max_relative_error"];
  EXPECT_LT(std::abs(ea - eg), 1e-7 * std::abs(eg)) << ea << " vs " << eg;
  EXPECT_LT(std::abs(erra - errg), 1e-4 * errg) << erra << " vs " << errg;
  std::printf("plate with a hole 42 x 42: ADR %d iterations (residual %.2e), GMRES %d; elastic energy %.12g vs %.12g; "
              "error vs Kirsch %.6e vs %.6e\n", int(a["solver"]["iterations"]), double(a["solver"]["relative_residual"]),
              int(g["solver"]["iterations"]), ea, eg, erra, errg);
}

// The same quasi-static fracture run with solver.method: adr breaks the same nodes and releases the same energy as
// with GMRES (the last solve starts from pieces the crack has cut off the loaded faces: their rhs is near 0, so ADR's
// tolerance is relative to the initial residual there).
TEST(MechanicsStatic, AdaptiveDynamicRelaxationBreaksTheSameNodes) {
  const auto g = run(strip(", G0: 3.8", 0.45, 0.225), "static-frac-gmres");
  const auto a = run(strip(", G0: 3.8", 0.45, 0.225, ", method: adr, max_iterations: 1000000"), "static-frac-adr");
  EXPECT_TRUE(bool(a["solver"]["converged"]));
  EXPECT_EQ(int(a["broken_nodes"]), int(g["broken_nodes"]));
  const double fg = g["energy"]["fracture"], fa = a["energy"]["fracture"];
  EXPECT_LT(std::abs(fa - fg), 1e-8 * fg) << fa << " vs " << fg;
  std::printf("static strip, ADR vs GMRES: %d vs %d broken nodes, E_frac %.12g vs %.12g, %d vs %d iterations\n",
              int(a["broken_nodes"]), int(g["broken_nodes"]), fa, fg, int(a["solver"]["iterations"]),
              int(g["solver"]["iterations"]));
}
