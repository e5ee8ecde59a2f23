// A CSV file written row by row (probes.csv): buffered, flushed on demand, resumable after a restart.
#pragma once
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

namespace horizon::io {

/// The lines of the CSV file `path` up to and including the last row with step <= `through_step` (rows start with
/// their integer step), header first, when the file exists and its first line is `header`; else `header` alone.
/// Each line ends in a newline. For continuing a run's CSV in place after a restart from step `through_step`.
std::string csv_rows_through(const std::filesystem::path& path, const std::string& header, std::int64_t through_step);

/// Rows "step,t,v0,v1,..." appended to a file and flushed at every flush() (the run loop flushes at outputs and
/// checkpoints), so a killed run keeps every row up to its last flush. Values are written with 17 significant digits.
class CsvStream {
 public:
  /// Starts `path` with the header line, or, with resume_after_step >= 0 and an existing file of the same header,
  /// keeps its rows with step <= resume_after_step (those written after the checkpoint are dropped) and appends.
  /// Throws RuntimeError when the file cannot be written.
  CsvStream(std::filesystem::path path, const std::string& header, std::int64_t resume_after_step = -1);
  ~CsvStream();
  CsvStream(const CsvStream&) = delete;
  CsvStream& operator=(const CsvStream&) = delete;
  void row(std::int64_t step, double t, const std::vector<double>& values);
  /// Writes the buffered rows through to the file (fflush); throws RuntimeError on failure (disk full).
  void flush();
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  std::FILE* f_ = nullptr;
  std::string buf_;
};

}  // namespace horizon::io
