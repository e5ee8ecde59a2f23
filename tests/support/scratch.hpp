// Test helper: scratch directories unique to the test process (ctest runs test cases in parallel processes).
#pragma once
#include <unistd.h>

#include <filesystem>
#include <string>

namespace horizon::testing {

/// <tmp>/horizon-<pid>/<name>: distinct for every test process, stable within one.
inline std::string hz(const std::string& name) {
  static const std::filesystem::path root =
      std::filesystem::temp_directory_path() / ("horizon-" + std::to_string(::getpid()));
  return (root / name).string();
}

}  // namespace horizon::testing
