// The problem interface every deck's `problem:` maps to, and the registry the CLI dispatches through.
#pragma once
#include <nlohmann/json.hpp>

#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "horizon/core/deck.hpp"

namespace horizon {

class OutputDir;

/// Options that come from the command line rather than the deck.
struct RunOptions {
  bool quiet = false;                            ///< no progress line
  int threads = 0;                               ///< 0: deck value, else all cores
  std::optional<std::filesystem::path> restart;  ///< checkpoint to continue from
  std::string backend;                           ///< empty: deck value
};

/// A validated problem. Construction (through the registry) reads and checks the whole deck and does
/// no numerical work; run() computes, writes its files into `out` and returns the summary, which the
/// caller writes last as summary.json.
class Problem {
 public:
  virtual ~Problem() = default;
  /// Where run() writes (deck key output.dir).
  virtual std::filesystem::path output_dir() const = 0;
  virtual nlohmann::json run(const OutputDir& out, const RunOptions& options) = 0;
};

using ProblemFactory = std::function<std::unique_ptr<Problem>(const DeckNode& root)>;

struct ProblemInfo {
  std::string name;         ///< value of `problem:` in the deck
  std::string description;  ///< one line for `horizon list`
  ProblemFactory make;
};

/// All problem types compiled in.
const std::vector<ProblemInfo>& problem_registry();

/// Reads `problem:` and the rest of the deck, checks for unknown keys. Throws InputError.
std::unique_ptr<Problem> make_problem(const Deck& deck);

/// What `horizon list` prints beyond problems (methods, kernels, backends), as name -> items.
std::vector<std::pair<std::string, std::vector<std::string>>> capabilities();

}  // namespace horizon
