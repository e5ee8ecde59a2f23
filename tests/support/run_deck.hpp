// Test helper: load a deck (file or text), run it into a fresh temporary directory, return the summary.
#pragma once
#include <gtest/gtest.h>

#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "horizon/core/deck.hpp"
#include "horizon/core/output.hpp"
#include "horizon/core/problem.hpp"
#include "horizon/registry/registry.hpp"

namespace horizon::testing {

inline std::filesystem::path fresh_dir(const std::string& tag) {
  static std::mt19937_64 rng(std::random_device{}());
  auto dir = std::filesystem::temp_directory_path() / ("horizon-test-" + tag + "-" + std::to_string(rng()));
  std::filesystem::remove_all(dir);
  return dir;
}

inline std::string example(const std::string& rel) { return std::string(HORIZON_SOURCE_DIR) + "/examples/" + rel; }

/// Runs a deck with overrides into a temporary output directory; returns summary.json's content. As `horizon run`
/// does, a restart from a checkpoint inside `out` continues that run in place (its files stay).
inline nlohmann::json run_deck(const Deck& deck, const std::filesystem::path& out, const RunOptions& opt = {}) {
  auto problem = registry::make_problem(deck);
  namespace fs = std::filesystem;
  const bool in_place = opt.restart && fs::weakly_canonical(opt.restart->parent_path()) == fs::weakly_canonical(out);
  OutputDir dir(out, true, in_place);
  dir.write("deck.resolved.yaml", deck.resolved());
  nlohmann::json s = problem->run(dir, opt);
  dir.write_json("summary.json", s);
  return s;
}

inline nlohmann::json run_example(const std::string& rel, std::vector<std::string> overrides = {}) {
  auto out = fresh_dir("example");
  overrides.push_back("output.dir=\"" + out.string() + "\"");
  RunOptions opt;
  opt.quiet = true;
  auto s = run_deck(Deck::load(example(rel), overrides), out, opt);
  std::filesystem::remove_all(out);
  return s;
}

/// Expects `f` to throw InputError whose message contains every string in `needles`.
template <class F>
void expect_input_error(F&& f, const std::vector<std::string>& needles) {
  try {
    f();
    ADD_FAILURE() << "expected an InputError";
  } catch (const InputError& e) {
    std::string msg = e.what();
    for (const auto& n : needles) EXPECT_NE(msg.find(n), std::string::npos) << "message: " << msg << "\nmissing: " << n;
  }
}

}  // namespace horizon::testing
