// Error types and the exit codes the CLI maps them to.
#pragma once
#include <stdexcept>
#include <string>

namespace horizon {

/// Exit codes of the `horizon` executable.
enum ExitCode : int {
  kExitOk = 0,
  kExitRuntime = 1,     ///< runtime failure (solver, I/O, blow-up)
  kExitInput = 2,       ///< bad input: deck, override or command line
  kExitSigint = 130,    ///< interrupted by SIGINT
  kExitSigterm = 143,   ///< interrupted by SIGTERM
};

/// Bad input. what() is the complete, located message: "DECK:LINE: key.path: what was expected".
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& located_message) : std::runtime_error(located_message) {}
};

/// A failure while running a valid deck (exit code 1).
class RuntimeError : public std::runtime_error {
 public:
  explicit RuntimeError(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace horizon
