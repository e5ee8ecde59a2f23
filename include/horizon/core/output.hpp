// Output directories: created on demand, locked against a second process, files written atomically.
#pragma once
#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>

namespace horizon {

/// Writes `content` to `path` through a temporary file in the same directory and a rename,
/// so a reader (or a crash) never sees a half-written file. Throws RuntimeError on failure.
void write_file_atomic(const std::filesystem::path& path, const std::string& content);

/// An output directory held for the lifetime of the object: creates it, takes `.horizon.lock` (an flock() on
/// the file, which holds this process's PID) and refuses a directory that another live process holds
/// (InputError naming its PID: exit 2), or one that holds a finished run's summary.json unless `force`
/// (RuntimeError). A lock file left by a dead process is taken over (the kernel released its flock). In an MPI
/// job only rank 0 locks the directory and writes through write()/write_json(); on the other ranks they do nothing.
class OutputDir {
 public:
  OutputDir(std::filesystem::path dir, bool force);
  ~OutputDir();
  OutputDir(const OutputDir&) = delete;
  OutputDir& operator=(const OutputDir&) = delete;

  const std::filesystem::path& path() const { return dir_; }
  std::filesystem::path file(const std::string& name) const { return dir_ / name; }
  void write(const std::string& name, const std::string& content) const;
  void write_json(const std::string& name, const nlohmann::json& j) const;

 private:
  void acquire(bool force);
  void release();
  std::filesystem::path dir_;
  std::filesystem::path lock_;
  int lock_fd_ = -1;  ///< the flock()ed .horizon.lock, -1 when not held
};

}  // namespace horizon
