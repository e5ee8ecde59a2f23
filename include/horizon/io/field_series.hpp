// 2D/3D fields as an HDF5 + XDMF time series that ParaView and VisIt open.
#pragma once
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "horizon/diffusion/grid.hpp"

namespace horizon::io {

/// One named field on the grid, in the grid's x-fastest layout with rows of `row` elements
/// (grid.padded_x() for FFT buffers, grid.cells[0] for packed arrays).
struct FieldView {
  std::string name;
  const double* data = nullptr;
  std::int64_t row = 0;
};

/// Writes `<dir>/<base>.h5` (one group per output, /step_000000/<field>, with attribute `time`) and
/// `<dir>/<base>.xmf`, an XDMF 2 temporal collection over a 2DCoRectMesh/3DCoRectMesh that is rewritten
/// atomically after every write, so an interrupted run leaves a readable series of what was written.
/// The HDF5 file is flushed after every write. Throws RuntimeError on I/O failure.
class FieldSeriesWriter {
 public:
  FieldSeriesWriter(std::filesystem::path dir, std::string base, const diffusion::Grid& grid);
  ~FieldSeriesWriter();
  FieldSeriesWriter(const FieldSeriesWriter&) = delete;
  FieldSeriesWriter& operator=(const FieldSeriesWriter&) = delete;

  /// Appends one output time with the given fields (each packed into a contiguous dataset).
  void write(double time, const std::vector<FieldView>& fields);
  /// Number of outputs written so far.
  int count() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace horizon::io
