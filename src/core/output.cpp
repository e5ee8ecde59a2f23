// Atomic file writes and the locked output directory.
#include "horizon/core/output.hpp"

#include <fmt/format.h>
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>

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

namespace {
// Marks a root-rank error that is bad input (exit 2) when it is passed to the other ranks as text.
constexpr char kInputMark = '\x01';
}  // namespace

OutputDir::OutputDir(fs::path dir, bool force) : dir_(std::move(dir)) {
  // In an MPI job only rank 0 creates and locks the directory (and writes files); the others learn the outcome.
  std::string error;
  if (parallel::root()) {
    try {
      acquire(force);
    } catch (const InputError& e) {
      error = std::string(1, kInputMark) + e.what();
    } catch (const RuntimeError& e) {
      error = e.what();
    }
  }
  try {
    parallel::agree_on_root_status(error);
  } catch (const RuntimeError& e) {
    std::string msg = e.what();
    if (!msg.empty() && msg[0] == kInputMark) throw InputError(msg.substr(1));
    throw;
  }
}

namespace {
long read_pid(int fd) {
  char buf[32] = {0};
  const ssize_t n = ::pread(fd, buf, sizeof buf - 1, 0);
  return n > 0 ? std::strtol(buf, nullptr, 10) : 0;
}
}  // namespace

void OutputDir::acquire(bool force) {
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec) throw RuntimeError(fmt::format("cannot create output directory {}: {}", dir_.string(), ec.message()));
  const fs::path lock = dir_ / ".horizon.lock";
  // The lock is an flock() on .horizon.lock, which also holds the owner's PID for the message: the kernel drops it
  // when its process dies however it dies (kill -9 included), so a lock file left behind is simply taken over.
  for (int attempt = 0; attempt < 8 && lock_fd_ < 0; ++attempt) {
    const int fd = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) throw RuntimeError(fmt::format("cannot create the lock file {}: {}", lock.string(), std::strerror(errno)));
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int err = errno;
      const long pid = read_pid(fd);
      ::close(fd);
      if (err == EWOULDBLOCK)  // a live process holds it: the command line names a directory in use (exit 2)
        throw InputError(fmt::format("output directory {} is in use by Horizon process {} (lock file {}); wait for "
                                     "it to finish, stop it, or choose another --out",
                                     dir_.string(), pid > 0 ? std::to_string(pid) : std::string("?"), lock.string()));
      throw RuntimeError(fmt::format("cannot lock {}: {}", lock.string(), std::strerror(err)));
    }
    // The holder we waited for may have removed the file between our open() and flock(): then retry.
    struct stat held {}, now {};
    if (::fstat(fd, &held) == 0 && ::stat(lock.c_str(), &now) == 0 && held.st_ino == now.st_ino &&
        held.st_dev == now.st_dev) {
      const std::string pid = fmt::format("{}\n", static_cast<int>(::getpid()));  // replaces a dead owner's PID
      if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, pid.data(), pid.size(), 0) != ssize_t(pid.size())) {
        ::close(fd);
        throw RuntimeError(fmt::format("cannot write the lock file {}: {}", lock.string(), std::strerror(errno)));
      }
      lock_fd_ = fd;
      lock_ = lock;
    } else {
      ::close(fd);
    }
  }
  if (lock_fd_ < 0) throw RuntimeError(fmt::format("cannot lock output directory {}", dir_.string()));
  if (!force && fs::exists(dir_ / "summary.json")) {
    release();
    throw RuntimeError(fmt::format(
        "output directory {} holds a finished run (summary.json); pass --force to overwrite it", dir_.string()));
  }
}

void OutputDir::release() {
  if (lock_fd_ < 0) return;
  std::error_code ec;
  fs::remove(lock_, ec);  // before the unlock: a process waiting on this inode then sees it is gone and retries
  ::close(lock_fd_);
  lock_fd_ = -1;
  lock_.clear();
}

OutputDir::~OutputDir() { release(); }

void OutputDir::write(const std::string& name, const std::string& content) const {
  if (!parallel::root()) return;
  write_file_atomic(dir_ / name, content);
}

void OutputDir::write_json(const std::string& name, const nlohmann::json& j) const {
  write(name, j.dump(2) + "\n");
}

}  // namespace horizon
