// In-place real-to-complex / complex-to-real FFTW plans on the padded grid layout, made once.
#pragma once
#include <fftw3.h>

#include <cstdint>
#include <string>
#include <vector>

#include "horizon/diffusion/grid.hpp"

namespace horizon::diffusion {

/// 64-byte aligned storage of doubles (FFTW SIMD alignment), zero-initialised.
class AlignedBuffer {
 public:
  AlignedBuffer() = default;
  explicit AlignedBuffer(std::int64_t n);
  ~AlignedBuffer();
  AlignedBuffer(const AlignedBuffer&) = delete;
  AlignedBuffer& operator=(const AlignedBuffer&) = delete;
  AlignedBuffer(AlignedBuffer&& o) noexcept;
  AlignedBuffer& operator=(AlignedBuffer&& o) noexcept;
  double* data() { return p_; }
  const double* data() const { return p_; }
  double& operator[](std::int64_t i) { return p_[i]; }
  double operator[](std::int64_t i) const { return p_[i]; }
  std::int64_t size() const { return n_; }

 private:
  double* p_ = nullptr;
  std::int64_t n_ = 0;
};

enum class Planner { estimate, measure };

/// Thread count actually used: 0 -> all cores (omp_get_num_procs()).
int resolve_threads(int threads);

/// Forward r2c and backward c2r plans on one padded buffer (grid.padded_size() doubles), in place.
/// Plans are made at construction (FFTW_MEASURE overwrites the buffer: construct before filling).
/// FFTW's c2r is unnormalised: backward(forward(u)) = N u.
class FftPair {
 public:
  FftPair(const Grid& g, double* buffer, int threads, Planner planner);
  ~FftPair();
  FftPair(const FftPair&) = delete;
  FftPair& operator=(const FftPair&) = delete;
  void forward();   ///< buffer (real, padded) -> spectrum (complex, (N_x/2+1) N_y N_z)
  void backward();  ///< spectrum -> buffer (real, padded; padding entries undefined)
  fftw_complex* spectrum() { return reinterpret_cast<fftw_complex*>(buf_); }

 private:
  double* buf_;
  fftw_plan fwd_ = nullptr, bwd_ = nullptr;
};

/// FFTW wisdom as text (stored in checkpoints so that a restart plans exactly the same transforms).
std::string export_fft_wisdom();
void import_fft_wisdom(const std::string& text);

}  // namespace horizon::diffusion
