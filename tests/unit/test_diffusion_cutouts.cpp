// Cutout volume constraints (spheres next to local faces) and the mid-plane slice output of problem: diffusion.
#include "support/scratch.hpp"
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "horizon/core/deck.hpp"
#include "horizon/core/errors.hpp"
#include "horizon/core/output.hpp"
#include "horizon/core/problem.hpp"
#include "horizon/registry/registry.hpp"

namespace {

// 2D box [-1,1]^2 minus a disk ("sphere" in 2D); u = x on x-/x+ (Dirichlet), zero flux on y-/y+.
std::string sphere_deck(const std::string& cutout_boundary, const std::string& dir) {
  return R"(problem: diffusion
diffusivity: 1
horizon: 0.2
kernel: {type: conic, c: 12/delta^3}
domain:
  omega: {lo: [-1, -1], hi: [1, 1]}
  cutouts:
    - {shape: sphere, center: [0.1, 0], radius: 0.35)" + cutout_boundary + R"(}
boundary:
  x-: {type: dirichlet, value: -1}
  x+: {type: dirichlet, value: 1}
  y-: {type: neumann, value: 0}
  y+: {type: neumann, value: 0}
discretization: {cells: [48, 48], planner: estimate}
time: {t_final: 0.05}
initial: x
exact: x
output: {dir: )" + dir + R"(, slices: true, every: 0}
)";
}

std::string error_of(const std::string& text) {
  try {
    (void)horizon::registry::make_problem(horizon::Deck::from_string(text));
  } catch (const horizon::InputError& e) {
    return e.what();
  }
  return "";
}

nlohmann::json run(const std::string& text) {
  auto p = horizon::registry::make_problem(horizon::Deck::from_string(text));
  std::filesystem::remove_all(p->output_dir());
  horizon::OutputDir out(p->output_dir(), true);
  horizon::RunOptions o;
  o.quiet = true;
  o.threads = 1;
  return p->run(out, o);
}

}  // namespace

TEST(DiffusionCutouts, SphereNeedsAVolumeConstraint) {
  std::string e = error_of(sphere_deck("", horizon::testing::hz("sph0")));
  EXPECT_NE(e.find("is a sphere"), std::string::npos) << e;
  EXPECT_NE(e.find("volume"), std::string::npos) << e;
}

TEST(DiffusionCutouts, SphereFaceNamesAreRejected) {
  std::string e = error_of(sphere_deck(", boundary: {top: {type: neumann, value: 0}}", horizon::testing::hz("sph1")));
  EXPECT_NE(e.find("has no face 'top'"), std::string::npos) << e;
}

TEST(DiffusionCutouts, VolumeAndFacesOnOneCutoutAreRejected) {
  std::string e = error_of(sphere_deck(", boundary: {volume: x, top: {type: neumann, value: 0}}", horizon::testing::hz("sph2")));
  EXPECT_NE(e.find("either boundary.volume or face conditions"), std::string::npos) << e;
}

TEST(DiffusionCutouts, CutoutVolumeWithGlobalVolumeIsRejected) {
  std::string d = sphere_deck(", boundary: {volume: x}", horizon::testing::hz("sph3"));
  d.replace(d.find("  x-: {type: dirichlet"), std::string("  x-: {type: dirichlet, value: -1}\n  x+: {type: dirichlet, value: 1}\n  y-: {type: neumann, value: 0}\n  y+: {type: neumann, value: 0}\n").size(), "  volume: x\n");
  std::string e = error_of(d);
  EXPECT_NE(e.find("cannot be combined with boundary.volume"), std::string::npos) << e;
}

// u = x is a steady solution: the outer fictitious nodes reproduce linear fields exactly and the sphere's Gamma nodes
// get g = x from the cutout volume constraint, so u stays x to round-off.
TEST(DiffusionCutouts, SphereVolumeKeepsLinearFieldSteady) {
  auto s = run(sphere_deck(", boundary: {volume: x}", horizon::testing::hz("sph4")));
  EXPECT_LT(s["max_relative_error"].get<double>(), 1e-12);
  EXPECT_GT(s["nodes"]["gamma"].get<int>(), 0);
  // With a wrong value on the sphere (g = 0) the field must move: the constraint is really applied.
  auto w = run(sphere_deck(", boundary: {volume: 0}", horizon::testing::hz("sph5")));
  EXPECT_GT(w["max_relative_error"].get<double>(), 1e-3);
}

TEST(DiffusionCutouts, SlicesAreWrittenAtEveryOutput) {
  auto s = run(sphere_deck(", boundary: {volume: x}", horizon::testing::hz("sph6")));
  int slices = 0;
  for (const auto& o : s["outputs"])
    if (o.contains("plane")) {
      ++slices;
      std::ifstream f((horizon::testing::hz("sph6") + "/") + o["file"].get<std::string>());
      std::string header;
      std::getline(f, header);
      EXPECT_EQ(header, "x,y,u,u_exact,error,in_omega");
      int lines = 0;
      for (std::string l; std::getline(f, l);) ++lines;
      EXPECT_EQ(lines, 48 * 48);
    }
  EXPECT_EQ(slices, 2);  // initial and final
}

// A cutout may cross a face of the Omega box only where the face is a symmetry plane (the quarter-cube example);
// every other crossing is refused naming the cutout, the face and what is missing.
TEST(DiffusionCutouts, CrossingOnlyASymmetryPlane) {
  const std::string deck = std::string(HORIZON_SOURCE_DIR) + "/examples/diffusion-3d-cube-cutout-quarter/deck.yaml";
  auto error = [&](std::vector<std::string> ov) {
    ov.push_back("output.dir=" + horizon::testing::hz("cross"));
    try {
      (void)horizon::registry::make_problem(horizon::Deck::load(deck, ov));
    } catch (const horizon::InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(error({}), "");
  EXPECT_EQ(error({"discretization.cells=[80,80,128]"}), "");  // the same nodes at 4x the resolution
  auto penny_at = [](const std::string& center) {
    return "domain.cutouts=[{shape: cylinder, center: " + center + ", radius: 0.7, half_length: 0.1, axis: z, boundary: "
           "{top: {type: neumann, value: 0}, bottom: {type: neumann, value: 0}}}]";
  };
  auto box_cut = [](const std::string& x_minus) {  // a box cutout across x = 0 and y = 0
    const std::string z = "{type: neumann, value: 0}";
    return "domain.cutouts=[{shape: box, lo: [-0.3, -0.3, -0.1], hi: [0.3, 0.3, 0.1], boundary: {x-: " + x_minus +
           ", x+: " + z + ", y-: " + z + ", y+: " + z + ", z-: " + z + ", z+: " + z + "}}]";
  };
  EXPECT_EQ(error({box_cut("{type: neumann, value: 0}")}), "");  // the same condition on both: accepted
  struct Case {
    std::vector<std::string> ov;
    const char* why;
  };
  const std::vector<Case> cases{
      {{"boundary.x-={type: dirichlet, value: 0}"}, "boundary.x- is not a zero-flux Neumann face"},
      {{"boundary.y-={type: neumann, value: 0.5}"}, "boundary.y- is not a zero-flux Neumann face"},
      {{"boundary.x-={type: neumann, value: 0*t + y}"}, "boundary.x- is not a zero-flux Neumann face"},
      {{penny_at("[0.05, 0, 0]")}, "not symmetric about the face x-"},
      {{"domain.omega={lo: [0.02, 0, -1], hi: [1, 1, 1]}", penny_at("[0.02, 0, 0]")},
       "lies neither on a node layer nor midway"},
      {{"domain.cutouts=[{shape: cylinder, center: [0, 0, 0], radius: 0.7, half_length: 0.1, axis: z, "
        "boundary: {volume: 0}}]"},
       "a cutout with a volume constraint"},
      {{box_cut("{type: neumann, value: 1}")}, "faces x- and x+ on either side of the plane carry different"},
  };
  for (const Case& c : cases) {
    const std::string e = error(c.ov);
    EXPECT_NE(e.find("domain.cutouts[0]"), std::string::npos) << c.ov[0] << ": " << e;
    EXPECT_NE(e.find("crosses the face"), std::string::npos) << c.ov[0] << ": " << e;
    EXPECT_NE(e.find(c.why), std::string::npos) << c.ov[0] << ": " << e;
  }
}
