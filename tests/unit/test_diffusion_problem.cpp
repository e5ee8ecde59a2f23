// Unit tests of the diffusion deck: one test per bad-input case, fictitious-node linear fixed points, restart bit-for-bit.
#include "support/scratch.hpp"
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "horizon/core/deck.hpp"
#include "horizon/core/errors.hpp"
#include "horizon/core/limits.hpp"
#include "horizon/core/output.hpp"
#include "horizon/core/problem.hpp"
#include "horizon/registry/registry.hpp"
#include "horizon/io/checkpoint.hpp"

namespace {

std::string deck_1d(const std::string& extra_boundary = "", const std::string& cells = "[96]",
                    const std::string& dt = "1.0e-2", const std::string& horizon = "0.2") {
  return R"(problem: diffusion
diffusivity: 0.2
horizon: )" + horizon + R"(
kernel: {type: conic, c: 12/delta^3}
domain:
  omega: {lo: [-1], hi: [1]}
boundary:
)" + (extra_boundary.empty() ? "  x-: {type: dirichlet, value: -1}\n  x+: {type: dirichlet, value: 1}\n" : extra_boundary) +
         R"(discretization: {cells: )" + cells + R"(}
time: {dt: )" + dt + R"(, t_final: 0.5}
initial: x + sin(pi*x)
output: {dir: /tmp/hz/unused}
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

nlohmann::json run_deck(const std::string& text, const std::string& dir, horizon::RunOptions opt = {}) {
  auto deck = horizon::Deck::from_string(text, "<deck>", {"output.dir=" + dir});
  auto p = horizon::registry::make_problem(deck);
  std::filesystem::remove_all(dir);
  horizon::OutputDir out(p->output_dir(), true);
  opt.quiet = true;
  return p->run(out, opt);
}

}  // namespace

TEST(DiffusionDeck, ValidDeckParses) { EXPECT_EQ(error_of(deck_1d()), ""); }

TEST(DiffusionDeck, CellsBelowTwo) {
  std::string e = error_of(deck_1d("", "[1]"));
  EXPECT_NE(e.find("discretization.cells"), std::string::npos) << e;
}

TEST(DiffusionDeck, HorizonNotResolved) {
  std::string e = error_of(deck_1d("", "[8]"));  // spacing 2.4/8 = 0.3 > delta = 0.2
  EXPECT_NE(e.find("horizon"), std::string::npos) << e;
  EXPECT_NE(e.find("not resolved"), std::string::npos) << e;
}

TEST(DiffusionDeck, HorizonWiderThanBox) {
  std::string d = deck_1d();
  d.replace(d.find("  omega: {lo: [-1], hi: [1]}"), 28, "  omega: {lo: [-1], hi: [1]}\n  box: {lo: [-1.1], hi: [1.1]}");
  std::string e = error_of(d);
  EXPECT_NE(e.find("horizon"), std::string::npos) << e;
  EXPECT_NE(e.find("wider than the box"), std::string::npos) << e;
}

TEST(DiffusionDeck, DtAboveLimitUnlessForced) {
  std::string e = error_of(deck_1d("", "[96]", "0.04"));  // limit 2/(nu beta) ~ 0.033
  EXPECT_NE(e.find("time.dt"), std::string::npos) << e;
  EXPECT_NE(e.find("stability limit"), std::string::npos) << e;
  std::string forced = deck_1d("", "[96]", "0.04");
  forced.replace(forced.find("t_final: 0.5}"), 13, "t_final: 0.5, force_dt: true}");
  EXPECT_EQ(error_of(forced), "");
}

TEST(DiffusionDeck, BoundaryOnMissingFace) {
  std::string e = error_of(deck_1d("  x-: {type: dirichlet, value: -1}\n  x+: {type: dirichlet, value: 1}\n"
                                   "  y+: {type: neumann, value: 0}\n"));
  EXPECT_NE(e.find("boundary.y+"), std::string::npos) << e;
}

TEST(DiffusionDeck, MissingFaceCondition) {
  std::string e = error_of(deck_1d("  x-: {type: dirichlet, value: -1}\n"));
  EXPECT_NE(e.find("boundary.x+"), std::string::npos) << e;
}

TEST(DiffusionDeck, ExpressionThatDoesNotParse) {
  std::string d = deck_1d();
  d.replace(d.find("initial: x + sin(pi*x)"), 22, "initial: x + sin(pi*x");
  std::string e = error_of(d);
  EXPECT_NE(e.find("initial"), std::string::npos) << e;
  EXPECT_NE(e.find("does not parse"), std::string::npos) << e;
  std::string e2 = error_of(deck_1d("  x-: {type: dirichlet, value: -1 + q}\n  x+: {type: dirichlet, value: 1}\n"));
  EXPECT_NE(e2.find("boundary.x-.value"), std::string::npos) << e2;
}

TEST(DiffusionDeck, UnknownKeyIsAnError) {
  std::string d = deck_1d() + "colour: blue\n";
  EXPECT_NE(error_of(d).find("colour"), std::string::npos);
}

// A steady linear profile is an exact fixed point of FCBM-EC with fictitious nodes (A.2, A.4 with the corrected sign).
TEST(DiffusionFictitious, DirichletLinearProfileIsFixedPoint) {
  for (const char* mirror : {"interpolate", "nearest"}) {
    std::string d = deck_1d(std::string("  mirror: ") + mirror +
                            "\n  x-: {type: dirichlet, value: -0.5}\n  x+: {type: dirichlet, value: 1.5}\n");
    d.replace(d.find("initial: x + sin(pi*x)"), 22, "initial: 0.5 + x\nexact: 0.5 + x");
    auto s = run_deck(d, horizon::testing::hz("fix_d"));
    EXPECT_LT(s["max_relative_error"].get<double>(), 1e-13) << mirror;
  }
}

TEST(DiffusionFictitious, NeumannLinearProfileIsFixedPoint) {
  for (const char* mirror : {"interpolate", "nearest"}) {
    // u = 2 + 3x: q = grad u . n = -3 on x- (n = -1), +3 on x+.
    std::string d = deck_1d(std::string("  mirror: ") + mirror +
                            "\n  x-: {type: neumann, value: -3}\n  x+: {type: dirichlet, value: 5}\n");
    d.replace(d.find("initial: x + sin(pi*x)"), 22, "initial: 2 + 3*x\nexact: 2 + 3*x");
    auto s = run_deck(d, horizon::testing::hz("fix_n"));
    EXPECT_LT(s["max_relative_error"].get<double>(), 1e-13) << mirror;
  }
}

TEST(DiffusionFictitious, WrongNeumannSignIsNotAFixedPoint) {
  // The sign printed in A.4 (-2 q d) corresponds to q of the opposite sign here: the profile must drift.
  std::string d = deck_1d("  x-: {type: neumann, value: 3}\n  x+: {type: dirichlet, value: 5}\n");
  d.replace(d.find("initial: x + sin(pi*x)"), 22, "initial: 2 + 3*x\nexact: 2 + 3*x");
  auto s = run_deck(d, horizon::testing::hz("fix_w"));
  EXPECT_GT(s["max_relative_error"].get<double>(), 1e-3);
}

TEST(DiffusionRestart, BitForBit) {
  for (const char* variant : {"euler_ec", "rk4_vp"}) {
    std::string d = deck_1d() + "source: sin(pi*x)*exp(-t)\nprobes: [[0.3]]\n";
    d.replace(d.find("output: {dir: /tmp/hz/unused}"), 29, "output: {dir: /tmp/hz/unused, checkpoint_every: 20, keep_checkpoints: 0}");
    if (std::string(variant) == "rk4_vp")
      d.replace(d.find("time: {dt: 1.0e-2,"), 18, "constraint: {method: vp, penalty: 0.05}\ntime: {integrator: rk4, dt: 1.0e-2,");
    auto full = run_deck(d, horizon::testing::hz("full"));
    ASSERT_EQ(full["steps"].get<long long>(), 50);
    horizon::RunOptions opt;
    opt.restart = std::filesystem::path((horizon::testing::hz("full") + "/checkpoint_000020.h5"));
    auto part = run_deck(d, horizon::testing::hz("part"), opt);
    EXPECT_EQ(part["restarted_from_step"].get<long long>(), 20);
    auto a = horizon::io::read_checkpoint((horizon::testing::hz("full") + "/checkpoint_000050.h5")).arrays["u"];
    auto b = horizon::io::read_checkpoint((horizon::testing::hz("part") + "/checkpoint_000050.h5")).arrays["u"];
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a[i], b[i]) << variant << " node " << i;
    EXPECT_EQ(full["probes"][0]["u"].get<double>(), part["probes"][0]["u"].get<double>());
  }
}

// output.times: fields at the listed times, and the steps land on them (fixed steps shortened onto them, adaptive
// steps clamped to them); a list that does not ascend within (0, t_final] is refused naming the key.
TEST(DiffusionOutput, StepsLandOnOutputTimes) {
  for (const char* time : {"time: {dt: 1.0e-2, t_final: 0.5}",
                           "time: {dt: 0.25, t_final: 0.5, integrator: bdf2, rtol: 1e-4, atol: 1e-6}"}) {
    std::string d = deck_1d();
    d.replace(d.find("time: {dt: 1.0e-2, t_final: 0.5}"), 32, time);
    d.replace(d.find("output: {dir: /tmp/hz/unused}"), 29, "output: {dir: /tmp/hz/unused, times: [0.033, 0.25]}");
    const auto s = run_deck(d, horizon::testing::hz("times"));
    std::vector<double> at;
    for (const auto& o : s["outputs"])
      if (o["file"].get<std::string>().rfind("field_", 0) == 0) at.push_back(o["t"].get<double>());
    ASSERT_EQ(at.size(), 4u) << time;  // t = 0, the two listed times, t_final
    EXPECT_EQ(at[0], 0.0);
    EXPECT_NEAR(at[1], 0.033, 1e-15) << time;
    EXPECT_NEAR(at[2], 0.25, 1e-15) << time;
    EXPECT_EQ(at[3], 0.5);
  }
  for (const char* bad : {"[0.25, 0.033]", "[0.033, 0.6]", "[0, 0.25]", "[-1]"}) {
    std::string d = deck_1d();
    d.replace(d.find("output: {dir: /tmp/hz/unused}"), 29,
              std::string("output: {dir: /tmp/hz/unused, times: ") + bad + "}");
    const std::string e = error_of(d);
    EXPECT_NE(e.find("output.times"), std::string::npos) << bad << ": " << e;
  }
}

// --threads 1: the run, its setup included (the expression checks evaluate the deck's expressions on the grid in
// parallel), starts no OpenMP worker; an idle worker spinning in libgomp's wait would take the second core.
TEST(DiffusionThreads, OneThreadRunStartsNoWorker) {
  if (horizon::available_cpus() < 2) GTEST_SKIP() << "one CPU: every run has one thread";
  auto tasks = [] {
    return std::distance(std::filesystem::directory_iterator("/proc/self/task"), std::filesystem::directory_iterator{});
  };
  const auto before = tasks();
  horizon::registry::RunRequest r;
  r.deck_text = deck_1d();
  r.deck_file = "<deck>";
  r.out = horizon::testing::hz("one_thread");
  r.force = true;
  r.options.quiet = true;
  r.options.threads = 1;
  int code = -1;
  const auto s = horizon::registry::run_deck(r, code);
  EXPECT_EQ(code, 0);
  EXPECT_EQ(s["threads"].get<int>(), 1);
  EXPECT_EQ(tasks(), before) << "threads in this process before the run: " << before;
}
