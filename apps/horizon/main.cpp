// The `horizon` command line: parses arguments, dispatches to the library, prints errors, sets exit codes.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <cstdio>
#include <iostream>

#include "horizon/core/deck.hpp"
#include "horizon/core/errors.hpp"
#include "horizon/core/output.hpp"
#include "horizon/core/problem.hpp"
#include "horizon/core/version.hpp"

namespace {

std::string yaml_quoted(const std::string& s) {
  std::string q = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') q += '\\';
    q += c;
  }
  return q + "\"";
}

int run_deck(const std::string& deck_file, std::vector<std::string> overrides, const std::string& out,
             bool force, const horizon::RunOptions& options) {
  if (!out.empty()) overrides.push_back("output.dir=" + yaml_quoted(out));
  horizon::Deck deck = horizon::Deck::load(deck_file, overrides);
  auto problem = horizon::make_problem(deck);  // validates everything before anything is written
  horizon::OutputDir dir(problem->output_dir(), force);
  dir.write("deck.resolved.yaml", deck.resolved());
  nlohmann::json summary = problem->run(dir, options);
  summary["horizon_version"] = horizon::version();
  summary["deck"] = deck_file;
  dir.write_json("summary.json", summary);
  if (!options.quiet) std::fprintf(stderr, "horizon: results in %s\n", dir.path().c_str());
  int code = horizon::kExitOk;
  if (summary.contains("exit_code")) code = summary["exit_code"].get<int>();
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Horizon: peridynamic (nonlocal) models — bar boundary conditions and FCBM diffusion"};
  app.require_subcommand(0, 1);
  bool show_version = false;
  app.add_flag("--version", show_version, "print the version and exit");

  std::string deck_file, out_dir;
  std::vector<std::string> overrides;
  bool force = false;
  horizon::RunOptions options;
  std::string restart;

  auto* run = app.add_subcommand("run", "run one deck");
  run->add_option("deck", deck_file, "the input deck (YAML)")->required();
  run->add_option("overrides", overrides, "key.path=value overrides (value parsed as YAML)");
  run->add_option("--out", out_dir, "output directory (overrides output.dir)");
  run->add_flag("--quiet,-q", options.quiet, "no progress output");
  run->add_flag("--force", force, "overwrite an output directory that holds a finished run");
  run->add_option("--threads", options.threads, "threads (default: deck value, else all cores)")
      ->check(CLI::Range(1, 4096));
  run->add_option("--restart", restart, "continue from a checkpoint file");
  run->add_option("--backend", options.backend, "compute backend (see `horizon list`)");

  auto* check = app.add_subcommand("check", "validate a deck without running it");
  check->add_option("deck", deck_file, "the input deck (YAML)")->required();
  check->add_option("overrides", overrides, "key.path=value overrides");

  auto* list = app.add_subcommand("list", "print the problems, methods, kernels and backends compiled in");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return horizon::kExitInput;
  }

  if (show_version) {
    std::printf("horizon %s\n", horizon::version().c_str());
    return horizon::kExitOk;
  }
  try {
    if (*list) {
      for (const auto& [what, items] : horizon::capabilities())
        std::printf("%-20s %s\n", (what + ":").c_str(), fmt::format("{}", fmt::join(items, ", ")).c_str());
      return horizon::kExitOk;
    }
    if (*check) {
      horizon::Deck deck = horizon::Deck::load(deck_file, overrides);
      (void)horizon::make_problem(deck);
      std::printf("%s: ok\n", deck_file.c_str());
      return horizon::kExitOk;
    }
    if (*run) {
      if (!restart.empty()) options.restart = restart;
      return run_deck(deck_file, overrides, out_dir, force, options);
    }
    std::cout << app.help();
    return horizon::kExitInput;
  } catch (const horizon::InputError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return horizon::kExitInput;
  } catch (const horizon::RuntimeError& e) {
    std::fprintf(stderr, "horizon: error: %s\n", e.what());
    return horizon::kExitRuntime;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "horizon: internal error: %s\n", e.what());
    return horizon::kExitRuntime;
  }
}
