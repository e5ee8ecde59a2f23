// Atomic file writes and the locked output directory.
#include "horizon/core/output.hpp"

#include <fmt/format.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>

#include "horizon/core/errors.hpp"
#include "horizon/core/parallel.hpp"

namespace horizon {
namespace fs = std::filesystem;

void write_file_atomic(const fs::path& path, const std::string& content) {
  fs::path tmp = path;
  tmp += fmt::format(".tmp.{}", ::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw RuntimeError(fmt::format("cannot write {}: {}", tmp.string(), std::strerror(errno)));
    out << content;
    out.flush();
    if (!out) throw RuntimeError(fmt::format("cannot write {}: {}", tmp.string(), std::strerror(errno)));
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw RuntimeError(fmt::format("cannot rename {} to {}: {}", tmp.string(), path.string(), ec.message()));
}

OutputDir::OutputDir(fs::path dir, bool force) : dir_(std::move(dir)) {
  // In an MPI job only rank 0 creates and locks the directory (and writes files); the others learn the outcome.
  std::string error;
  if (parallel::root()) {
    try {
      acquire(force);
    } catch (const RuntimeError& e) {
      error = e.what();
    }
  }
  parallel::agree_on_root_status(error);
}

void OutputDir::acquire(bool force) {
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec) throw RuntimeError(fmt::format("cannot create output directory {}: {}", dir_.string(), ec.message()));
  lock_ = dir_ / ".horizon.lock";
  for (int attempt = 0; attempt < 2; ++attempt) {
    FILE* f = std::fopen(lock_.c_str(), "wx");  // exclusive create
    if (f) {
      std::fprintf(f, "%d\n", static_cast<int>(::getpid()));
      std::fclose(f);
      break;
    }
    long pid = 0;
    if (std::ifstream in(lock_); in) in >> pid;
    if (pid > 0 && (::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM))
      throw RuntimeError(fmt::format("output directory {} is in use by Horizon process {} (lock file {})",
                                     dir_.string(), pid, lock_.string()));
    fs::remove(lock_, ec);  // stale lock of a dead process
    if (attempt == 1) throw RuntimeError(fmt::format("cannot lock output directory {}", dir_.string()));
  }
  if (!force && fs::exists(dir_ / "summary.json")) {
    fs::remove(lock_, ec);
    lock_.clear();
    throw RuntimeError(fmt::format(
        "output directory {} holds a finished run (summary.json); pass --force to overwrite it", dir_.string()));
  }
}

OutputDir::~OutputDir() {
  if (!lock_.empty()) {
    std::error_code ec;
    fs::remove(lock_, ec);
  }
}

void OutputDir::write(const std::string& name, const std::string& content) const {
  if (!parallel::root()) return;
  write_file_atomic(dir_ / name, content);
}

void OutputDir::write_json(const std::string& name, const nlohmann::json& j) const {
  write(name, j.dump(2) + "\n");
}

}  // namespace horizon
