// `backend: cuda` for problem: mechanics in any build: not compiled in -> input error naming `backend` (exit 2);
// compiled in without a device -> runtime error (exit 1) "no usable CUDA device"; with a device -> the run, on cuda.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "horizon/core/deck.hpp"
#include "horizon/core/errors.hpp"
#include "horizon/core/output.hpp"
#include "horizon/engine/backend.hpp"
#include "horizon/registry/registry.hpp"

using namespace horizon;

namespace {

std::string mechanics_deck(const std::string& extra) {
  return R"(problem: mechanics
horizon: 0.15
material: {model: bond_based, E: 1.0, rho: 1.0}
domain:
  omega: {lo: [0, 0], hi: [1, 0.5]}
boundary:
  x-: {type: displacement, value: [0, 0]}
  x+: {type: traction, value: [0.01, 0]}
discretization: {cells: [28, 16], planner: estimate}
time: {integrator: verlet, t_final: 0.2}
output: {dir: /tmp/hz/unused, fields: false}
)" + extra;
}

// Runs the deck; returns "ok:<summary backend>", or "input:"/"runtime:" and the message.
std::string run_mechanics(const std::string& text, const std::string& backend) {
  auto dir = std::filesystem::temp_directory_path() / ("horizon-mechanics-backend-test-" + std::to_string(::getpid()));
  std::string result;
  try {
    std::vector<std::string> ov{"output.dir=\"" + dir.string() + "\"", "threads=1"};
    if (!backend.empty()) ov.push_back("backend=" + backend);
    auto deck = Deck::from_string(text, "<deck>", ov);
    auto p = registry::make_problem(deck);
    OutputDir out(p->output_dir(), true);
    RunOptions opt;
    opt.quiet = true;
    auto s = p->run(out, opt);
    result = "ok:" + s["backend"].get<std::string>();
  } catch (const InputError& e) {
    result = std::string("input:") + e.what();
  } catch (const RuntimeError& e) {
    result = std::string("runtime:") + e.what();
  }
  std::filesystem::remove_all(dir);
  return result;
}

}  // namespace

TEST(MechanicsBackend, CpuRuns) { EXPECT_EQ(run_mechanics(mechanics_deck(""), "cpu"), "ok:cpu"); }

TEST(MechanicsBackend, CudaIsAnInputErrorWithoutCudaAndARuntimeErrorWithoutADevice) {
  for (const std::string& precision : {std::string("double"), std::string("float")}) {
    const std::string e = run_mechanics(mechanics_deck("backend: cuda\nprecision: " + precision + "\n"), "");
#ifdef HORIZON_WITH_CUDA
    if (engine::cuda_device_count() == 0) {
      EXPECT_EQ(e.rfind("runtime:", 0), 0u) << e;
      EXPECT_NE(e.find("no usable CUDA device"), std::string::npos) << e;
    } else {
      EXPECT_EQ(e, "ok:cuda");
    }
#else
    EXPECT_EQ(e.rfind("input:", 0), 0u) << e;
    EXPECT_NE(e.find("backend: backend cuda: backend 'cuda' is not compiled into this horizon"), std::string::npos) << e;
    EXPECT_NE(e.find("HORIZON_ENABLE_CUDA"), std::string::npos) << e;
#endif
  }
}
