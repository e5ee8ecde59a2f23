// Checkpoints: named double arrays plus scalar and string metadata in one HDF5 file, written atomically.
#pragma once
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace horizon::io {

/// Everything needed to continue a run bit for bit.
struct Checkpoint {
  std::map<std::string, std::vector<double>> arrays;    ///< e.g. "u" (packed field), "w"
  std::map<std::string, double> scalars;                ///< e.g. "time"
  std::map<std::string, std::int64_t> integers;         ///< e.g. "step"
  std::map<std::string, std::string> strings;           ///< e.g. "deck_hash", "horizon_version"
};

/// Writes `c` to `path` (through `path`.tmp and a rename). Throws RuntimeError on failure.
void write_checkpoint(const std::filesystem::path& path, const Checkpoint& c);
/// Reads a checkpoint written by write_checkpoint. Throws RuntimeError when the file is missing,
/// is not a Horizon checkpoint, or is damaged.
Checkpoint read_checkpoint(const std::filesystem::path& path);

}  // namespace horizon::io
