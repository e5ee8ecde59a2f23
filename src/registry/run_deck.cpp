// The driver shared by the CLI, the tests and the Python API: deck -> problem -> output directory -> run -> summary.json.
#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "horizon/core/errors.hpp"
#include "horizon/core/limits.hpp"
#include "horizon/core/output.hpp"
#include "horizon/core/parallel.hpp"
#include "horizon/core/preflight.hpp"
#include "horizon/core/signals.hpp"
#include "horizon/core/text.hpp"
#include "horizon/core/version.hpp"
#include "horizon/engine/backend.hpp"
#include "horizon/io/checkpoint.hpp"
#include "horizon/registry/registry.hpp"

namespace horizon::registry {
namespace {

std::string yaml_quoted(const std::string& s) {
  std::string q = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') q += '\\';
    q += c;
  }
  return q + "\"";
}

// The overrides a checkpoint recorded (the original command line's), "" entries skipped.
std::vector<std::string> recorded_overrides(const io::Checkpoint& c) {
  std::vector<std::string> v;
  auto it = c.strings.find("overrides");
  if (it == c.strings.end()) return v;
  try {
    for (const auto& e : nlohmann::json::parse(it->second)) v.push_back(e.get<std::string>());
  } catch (const std::exception&) {
  }
  return v;
}

bool same_dir(const std::filesystem::path& a, const std::filesystem::path& b) {
  std::error_code e1, e2;
  auto ca = std::filesystem::weakly_canonical(a, e1), cb = std::filesystem::weakly_canonical(b, e2);
  return !e1 && !e2 && ca == cb;
}

nlohmann::json failed_summary(const Deck& deck, const std::string& deck_file, const Problem* problem,
                              const std::string& reason, int code, const char* status) {
  nlohmann::json failed;
  const YAML::Node name = deck.root().yaml()["problem"];
  if (name.IsScalar()) failed["problem"] = name.Scalar();
  failed["status"] = status;
  failed["reason"] = reason;
  failed["exit_code"] = code;
  if (auto* pre = dynamic_cast<const preflight::Preflighted*>(problem))
    failed["memory_estimate_bytes"] = pre->memory_estimate().bytes();
  failed["horizon_version"] = version();
  failed["deck"] = deck_file;
  return failed;
}

}  // namespace

Deck load_deck(const RunRequest& r) {
  std::vector<std::string> overrides;
  std::optional<std::string> restart_text;
  if (r.options.restart) {
    // The checkpoint's command-line overrides first (a restart need not repeat them); the deck itself by default.
    // An unreadable checkpoint with a deck file given is reported by the problem (which may refuse --restart
    // altogether, e.g. the bar): the deck is then read without recorded overrides.
    io::Checkpoint c;
    try {
      c = io::read_checkpoint(*r.options.restart);
    } catch (const RuntimeError& e) {
      if (r.deck_file.empty() && !r.deck_text)
        throw InputError(fmt::format("--restart {}: {}", r.options.restart->string(), e.what()));
    }
    overrides = recorded_overrides(c);
    if (r.deck_file.empty() && !r.deck_text) {
      auto full = c.strings.find("deck_full");
      if (full == c.strings.end())
        throw InputError(fmt::format("--restart {}: the checkpoint records no deck: give the deck file",
                                     r.options.restart->string()));
      restart_text = full->second;
      overrides.clear();  // the stored deck is already resolved with them
    }
  }
  overrides.insert(overrides.end(), r.overrides.begin(), r.overrides.end());
  if (r.backend) overrides.push_back("backend=" + yaml_quoted(*r.backend));
  if (r.out) {
    if (r.out->empty()) throw InputError("--out: expected a directory name, got an empty string");
    overrides.push_back("output.dir=" + yaml_quoted(*r.out));
  }
  if (restart_text) return Deck::from_string(*restart_text, r.options.restart->string() + " (its deck)", overrides);
  if (r.deck_text) return Deck::from_string(*r.deck_text, r.deck_file.empty() ? "<deck>" : r.deck_file, overrides);
  if (r.deck_file.empty()) throw InputError("run: give a deck file (or --restart CHECKPOINT)");
  return Deck::load(r.deck_file, overrides);
}

namespace {

// Command-line values checked before anything is read or written (exit 2, naming the option).
void check_request(const RunRequest& r) {
  if (r.out && r.out->empty()) throw InputError("--out: expected a directory name, got an empty string");
  if (!r.backend || *r.backend == "auto") return;
  const auto& names = engine::backend_names();
  if (std::find(names.begin(), names.end(), *r.backend) == names.end())
    throw InputError(fmt::format("--backend {}: unknown backend (expected one of: auto, {})", printable(*r.backend),
                                 fmt::join(names, ", ")));
  if (auto why = engine::backend_unavailable_reason(engine::parse_backend(*r.backend)); !why.empty())
    throw InputError("--backend " + *r.backend + ": " + why);
}

// summary.json, the run's last file: lists the files of the run that exist (what --force removes next time; pruned
// checkpoints are gone). On a full disk the failed summary reserved when the directory was opened takes its place.
void write_run_summary(OutputDir& dir, nlohmann::json& summary) {
  std::vector<std::string> files;
  auto add = [&](const std::string& f) {
    std::error_code ec;
    if (std::find(files.begin(), files.end(), f) == files.end() && std::filesystem::exists(dir.path() / f, ec))
      files.push_back(f);
  };
  for (const auto& f : dir.files()) add(f);
  if (summary.contains("files"))
    for (const auto& f : summary["files"]) add(f.get<std::string>());
  summary["files"] = files;
  dir.write_summary(summary);
}

// The exit code a finished summary stands for, after reporting a failed or interrupted run on stderr.
int conclude(const nlohmann::json& summary, const OutputDir& dir, bool quiet) {
  const std::string status = summary.value("status", "");
  int code = status == "failed" ? int(kExitRuntime) : int(kExitOk);
  if (summary.contains("exit_code")) code = summary["exit_code"].get<int>();
  if (parallel::root()) {
    if (status == "failed")
      std::fprintf(stderr, "horizon: error: %s\n",
                   printable_message(summary.value("reason", std::string("the run failed"))).c_str());
    if (status == "interrupted")
      std::fprintf(stderr, "horizon: %s\n", printable_message(summary.value("reason", std::string("interrupted"))).c_str());
    if (!quiet) std::fprintf(stderr, "horizon: results in %s\n", printable_message(dir.path().string()).c_str());
  }
  return code;
}

}  // namespace

nlohmann::json run_deck(const RunRequest& r, int& exit_code) {
  signals::Guard guard;  // SIGINT/SIGTERM set a flag from here on: setup, planning and the time loop answer it
  check_request(r);
  Deck deck = load_deck(r);
  // --threads is also OpenMP's default team from here on, so that setup passes (the deck's expression checks) start
  // no more workers than the run uses: an idle worker spinning in libgomp's wait takes a core from the run.
  if (r.options.threads > 0) omp_set_num_threads(capped_threads(r.options.threads));
  auto problem = make_problem(deck);  // validates everything (memory preflight included) before anything is written
  if (r.options.restart && !problem->restartable())
    throw InputError(fmt::format("--restart {}: the {} problem has no restart (it is solved in one go and writes no "
                                 "checkpoints; run it without --restart)",
                                 printable(r.options.restart->string()), deck.root().yaml()["problem"].Scalar()));
  RunOptions options = r.options;
  options.overrides = r.overrides;
  if (r.backend) options.overrides.push_back("backend=" + yaml_quoted(*r.backend));
  if (r.out) options.overrides.push_back("output.dir=" + yaml_quoted(*r.out));
  problem->check_run(options);  // e.g. a --restart checkpoint that cannot continue this deck: exit 2, nothing written
  signals::throw_if_pending("before the output directory was opened (nothing was written)");
  // Restarting into the directory of the checkpoint continues that run in place (no --force needed): its files stay
  // (the series goes on from the checkpoint, earlier checkpoints are kept), only its summary is replaced.
  const bool in_place = options.restart && same_dir(options.restart->parent_path(), problem->output_dir());
  OutputDir dir(problem->output_dir(), r.force, in_place);
  dir.reserve_summary(failed_summary(deck, r.deck_file, problem.get(),
                                     "summary.json could not be written at the end of the run (disk full?)",
                                     int(kExitRuntime), "failed"));
  nlohmann::json summary;
  try {
    dir.write("deck.resolved.yaml", deck.resolved());
    summary = problem->run(dir, options);
  } catch (const InputError&) {
    throw;  // bad input found late: exit 2, no summary, so that a corrected rerun needs no --force
  } catch (const Interrupted& e) {
    // SIGINT/SIGTERM between two units of work (e.g. the runs of a bar study): status interrupted, exit 130/143.
    summary = failed_summary(deck, r.deck_file, problem.get(), e.what(), e.exit_code(), "interrupted");
  } catch (const std::exception& e) {
    // A runtime failure after the directory was opened: summary.json says so (status failed), then exit 1.
    nlohmann::json failed = failed_summary(
        deck, r.deck_file, problem.get(),
        dynamic_cast<const RuntimeError*>(&e) ? std::string(e.what()) : std::string("internal error: ") + e.what(),
        int(kExitRuntime), "failed");
    try {
      write_run_summary(dir, failed);
    } catch (const std::exception&) {  // keep the original error
    }
    throw;
  }
  summary["horizon_version"] = version();
  summary["deck"] = r.deck_file;
  if (auto* pre = dynamic_cast<const preflight::Preflighted*>(problem.get()); pre && !summary.contains("memory_estimate_bytes"))
    summary["memory_estimate_bytes"] = pre->memory_estimate().bytes();
  write_run_summary(dir, summary);
  exit_code = conclude(summary, dir, r.options.quiet);
  return summary;
}

}  // namespace horizon::registry
