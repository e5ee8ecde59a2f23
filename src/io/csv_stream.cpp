// Streamed CSV rows with explicit flushes; on a restart the rows written after the checkpoint are dropped first.
#include "horizon/io/csv_stream.hpp"

#include <fmt/format.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "horizon/core/errors.hpp"
#include "horizon/core/output.hpp"

namespace horizon::io {

std::string csv_rows_through(const std::filesystem::path& path, const std::string& header, std::int64_t through_step) {
  std::string keep = header + "\n";
  std::ifstream in(path);
  std::string line;
  if (in && std::getline(in, line) && line == header) {
    while (std::getline(in, line)) {
      if (line.empty()) continue;
      char* end = nullptr;
      const long long step = std::strtoll(line.c_str(), &end, 10);
      if (end == line.c_str() || *end != ',' || step > through_step) break;
      keep += line + "\n";
    }
  }
  return keep;
}

CsvStream::CsvStream(std::filesystem::path path, const std::string& header, std::int64_t resume_after_step)
    : path_(std::move(path)) {
  const std::string keep = resume_after_step >= 0 ? csv_rows_through(path_, header, resume_after_step) : header + "\n";
  write_file_atomic(path_, keep);
  f_ = std::fopen(path_.c_str(), "a");
  if (!f_) throw RuntimeError(fmt::format("cannot append to {}: {}", path_.string(), std::strerror(errno)));
}

CsvStream::~CsvStream() {
  if (f_) {
    if (!buf_.empty()) std::fwrite(buf_.data(), 1, buf_.size(), f_);
    std::fclose(f_);
  }
}

void CsvStream::row(std::int64_t step, double t, const std::vector<double>& values) {
  buf_ += fmt::format("{},{:.17g}", step, t);
  for (double v : values) buf_ += fmt::format(",{:.17g}", v);
  buf_ += '\n';
  if (buf_.size() > (std::size_t(1) << 16)) flush();
}

void CsvStream::flush() {
  if (!f_) return;
  if (!buf_.empty() && std::fwrite(buf_.data(), 1, buf_.size(), f_) != buf_.size()) {
    const int e = errno;
    buf_.clear();
    throw RuntimeError(fmt::format("cannot write {}: {}", path_.string(), std::strerror(e)));
  }
  buf_.clear();
  if (std::fflush(f_) != 0) throw RuntimeError(fmt::format("cannot write {}: {}", path_.string(), std::strerror(errno)));
}

}  // namespace horizon::io
