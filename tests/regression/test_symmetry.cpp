// Symmetry planes: the cube example on a quarter of its box (zero-flux faces x = 0, y = 0 crossed by the penny
// cutout) is the full example's discrete solution on x, y >= 0 to round-off: fields (forward Euler) and the lifted
// adaptive BDF2 run's probes and steps (time.lift: box).
#include "support/run_deck.hpp"
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "horizon/core/deck.hpp"
#include "horizon/diffusion/model.hpp"
#include "horizon/diffusion/spec.hpp"

namespace {

using namespace horizon::diffusion;
using horizon::Deck;
using horizon::engine::NodeKind;

struct Field {
  horizon::Grid grid;
  std::vector<double> u;
  std::vector<NodeKind> kind;
};

Field run_steps(const std::string& example, const std::vector<std::string>& ov, int steps) {
  std::vector<std::string> all = ov;
  for (const char* o : {"output.fields=false", "output.slices=false", "reference=null", "threads=1"}) all.push_back(o);
  DiffusionSpec spec = read_spec(Deck::load(horizon::testing::example(example), all).root());
  DiffusionModel m(spec, 1);
  m.start();
  double t = 0;
  for (int n = 0; n < steps; ++n) {
    double dt = spec.time.dt;
    m.step(t, dt);
  }
  m.sync(t);
  const auto& g = m.system().local();
  return {g, std::vector<double>(m.u(), m.u() + g.padded_size()), m.system().domain().kind};
}

// The two runs' summaries: the same step count (summary key `steps_key`), `n` probes, each above `floor` in the full
// run (the probe sees the solution, not its initial 0) and equal in both to 1e-12.
void expect_same_probes(const nlohmann::json& full, const nlohmann::json& quarter, const char* steps_key,
                        std::size_t n, double floor) {
  EXPECT_EQ(full[steps_key], quarter[steps_key]);
  ASSERT_EQ(full["probes"].size(), n);
  ASSERT_EQ(quarter["probes"].size(), n);
  for (std::size_t p = 0; p < n; ++p) {
    const double a = full["probes"][p]["u"].get<double>(), b = quarter["probes"][p]["u"].get<double>();
    EXPECT_GT(a, floor) << p;
    EXPECT_NEAR(a, b, 1e-12) << "probe " << p;
  }
}

TEST(Symmetry, QuarterCubeEqualsFullCubeEuler) {
  const Field full = run_steps("diffusion-3d-cube-cutout/deck.yaml", {"reference=null"}, 300);
  const Field quarter = run_steps("diffusion-3d-cube-cutout-quarter/deck.yaml", {}, 300);
  const horizon::Grid& fg = full.grid;
  const horizon::Grid& qg = quarter.grid;
  ASSERT_DOUBLE_EQ(fg.spacing[0], qg.spacing[0]);
  std::int64_t off[3];
  for (int a = 0; a < 3; ++a) off[a] = std::llround((qg.lo[a] - fg.lo[a]) / fg.spacing[a]);
  EXPECT_EQ(off[0], 14);
  EXPECT_EQ(off[2], 0);
  double worst = 0, worst_mirror = 0;
  std::size_t omega = 0;
  for (std::int64_t k = 0; k < qg.cells[2]; ++k)
    for (std::int64_t j = 0; j < qg.cells[1]; ++j)
      for (std::int64_t i = 0; i < qg.cells[0]; ++i) {
        const std::int64_t q = qg.padded_index(i, j, k);
        if (quarter.kind[std::size_t(q)] != NodeKind::omega) continue;
        ++omega;
        const std::int64_t fi = i + off[0], fj = j + off[1], fk = k + off[2];
        const std::int64_t f = fg.padded_index(fi, fj, fk);
        ASSERT_EQ(full.kind[std::size_t(f)], NodeKind::omega) << i << " " << j << " " << k;
        worst = std::max(worst, std::abs(full.u[std::size_t(f)] - quarter.u[std::size_t(q)]));
        // The full run is itself even about x = 0 and y = 0 (node 16 of 32): its mirror node holds the same value.
        const std::int64_t fm = fg.padded_index(32 - fi, 32 - fj, fk);
        worst_mirror = std::max(worst_mirror, std::abs(full.u[std::size_t(f)] - full.u[std::size_t(fm)]));
      }
  EXPECT_GT(omega, 4000u);
  EXPECT_LT(worst, 1e-12) << "max |u_full - u_quarter| over the quarter's " << omega << " Omega nodes";
  EXPECT_LT(worst_mirror, 1e-12);
}

// The lifted adaptive BDF2 run (W built on the quarter box; the Gamma nodes of the penny beyond the symmetry planes
// carry the lift's correction D through both mirrors) takes the same steps and reaches the same probe values.
TEST(Symmetry, QuarterCubeEqualsFullCubeLiftedBdf2) {
  const std::vector<std::string> ov{"time.integrator=bdf2", "time.dt=0.05", "time.rtol=1e-4", "time.atol=1e-6",
                                    "time.lift=box", "time.t_final=0.05", "output.fields=false",
                                    "output.every=0", "reference=null", "threads=2",
                                    "probes=[[0,0,0.5],[0,0,-0.5],[0.9,0,0],[0,0,0.15],[0.3,0.5,0.12],[0.6,0.2,-0.3]]"};
  std::vector<std::string> f = ov, q = ov;
  f.push_back("discretization.cells=[64,64,64]");
  f.push_back("output.slices=false");
  q.push_back("discretization.cells=[40,40,64]");
  const auto full = horizon::testing::run_example("diffusion-3d-cube-cutout/deck.yaml", f);
  const auto quarter = horizon::testing::run_example("diffusion-3d-cube-cutout-quarter/deck.yaml", q);
  expect_same_probes(full, quarter, "accepted_steps", 6, 1e-3);
}

// A box cutout across both planes with Dirichlet faces: its faces beyond the planes are never mirrored through, the
// nodes on a plane inside it take the face inside (their tie in the full cube averages two equal mirrors).
TEST(Symmetry, QuarterCubeEqualsFullCubeBoxCutout) {
  const std::vector<std::string> ov{
      "domain.cutouts=[{shape: box, lo: [-0.3,-0.3,-0.1], hi: [0.3,0.3,0.1], boundary: {x-: {type: dirichlet, value: "
      "0.5}, x+: {type: dirichlet, value: 0.5}, y-: {type: neumann, value: 0}, y+: {type: neumann, value: 0}, z-: "
      "{type: neumann, value: 0}, z+: {type: neumann, value: 0}}}]",
      "probes=[[0,0,0.5],[0.35,0,0],[0,0.35,0.05],[0.2,0.1,0.15],[0.6,0.6,-0.12]]", "time.t_final=0.05",
      "output.fields=false", "output.every=0", "reference=null", "threads=1"};
  std::vector<std::string> f = ov;
  f.push_back("output.slices=false");
  const auto full = horizon::testing::run_example("diffusion-3d-cube-cutout/deck.yaml", f);
  const auto quarter = horizon::testing::run_example("diffusion-3d-cube-cutout-quarter/deck.yaml", ov);
  expect_same_probes(full, quarter, "steps", 5, 0.1);
}

}  // namespace
