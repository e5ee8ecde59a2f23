// In-place real-to-complex / complex-to-real FFTW plans (double and float) on the padded grid layout, made once.
#pragma once
#include <fftw3.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "horizon/core/grid.hpp"

namespace horizon::engine {

/// 64-byte aligned storage (FFTW SIMD alignment) of n elements of T (double or float), zero-initialised.
template <class T>
class BasicAlignedBuffer {
 public:
  BasicAlignedBuffer() = default;
  explicit BasicAlignedBuffer(std::int64_t n);
  ~BasicAlignedBuffer();
  BasicAlignedBuffer(const BasicAlignedBuffer&) = delete;
  BasicAlignedBuffer& operator=(const BasicAlignedBuffer&) = delete;
  BasicAlignedBuffer(BasicAlignedBuffer&& o) noexcept;
  BasicAlignedBuffer& operator=(BasicAlignedBuffer&& o) noexcept;
  T* data() { return p_; }
  const T* data() const { return p_; }
  T& operator[](std::int64_t i) { return p_[i]; }
  T operator[](std::int64_t i) const { return p_[i]; }
  std::int64_t size() const { return n_; }
  /// Frees the storage (size 0).
  void release();

 private:
  T* p_ = nullptr;
  std::int64_t n_ = 0;
};
using AlignedBuffer = BasicAlignedBuffer<double>;
using AlignedBufferF = BasicAlignedBuffer<float>;

/// FFTW planner effort: FFTW_ESTIMATE, FFTW_MEASURE, FFTW_PATIENT (deck `discretization.planner`).
enum class Planner { estimate, measure, patient };
/// Floating-point type of the FFT path (deck `precision`): fftw (double) or fftwf (float).
enum class Precision { f64, f32 };

Planner parse_planner(const std::string& s);  ///< "estimate" | "measure" | "patient" (throws std::invalid_argument)
const char* planner_name(Planner p);
const char* precision_name(Precision p);      ///< "double" | "float"

/// Thread count actually used: 0 -> all available CPUs, and never more than those (capped_threads(), core/limits.hpp).
int resolve_threads(int threads);

/// Process-wide FFT settings. Applied at the next plan.
struct FftSettings {
  /// Cache wisdom on disk (directory wisdom_dir()); off when HORIZON_FFTW_WISDOM=off in the environment.
  bool wisdom_cache = true;
  /// Planning time limit in seconds for plans of >= large_plan_nodes nodes (fftw_set_timelimit; <= 0: none).
  double time_limit_s = 20.0;
  std::int64_t large_plan_nodes = std::int64_t(1) << 18;
  /// Run FFTW's threads on the OpenMP pool (fftw_threads_set_callback) instead of FFTW's own pthreads,
  /// so that the two threading layers never spin against each other. Env HORIZON_FFTW_OMP=0 turns it off.
  bool fftw_on_openmp = true;
};
FftSettings& fft_settings();

/// Where wisdom is cached: $XDG_CACHE_HOME/horizon or ~/.cache/horizon (HORIZON_WISDOM_DIR overrides).
std::filesystem::path wisdom_dir();
/// The wisdom file for one transform: fftw-wisdom-<double|float>-<Nz>x<Ny>x<Nx>-t<threads>.txt.
std::filesystem::path wisdom_file(const Grid& g, Precision p, int threads);

/// While alive, FFTW's accumulated wisdom of precision T is set aside (exported and forgotten; restored by the
/// destructor), so that an FFTW_ESTIMATE plan made meanwhile depends on the problem alone. FFTW_ESTIMATE otherwise
/// uses any wisdom the process holds for the problem (FFTW manual, "Planner Flags"), e.g. a plan measured earlier in
/// the same process for a grid of that size, whose choice depends on timings: `planner: estimate` runs (the
/// reproducible setting) would then differ in the last bits with the process's history. Not safe against planning on
/// another thread meanwhile: BasicFftPair uses it under its planner lock; the FFTW-MPI slab plans are made on one thread.
template <class T>
class WisdomSetAside {
 public:
  WisdomSetAside();
  ~WisdomSetAside();
  WisdomSetAside(const WisdomSetAside&) = delete;
  WisdomSetAside& operator=(const WisdomSetAside&) = delete;

 private:
  std::string saved_;
};

/// Forward r2c and backward c2r plans on one padded buffer (grid.padded_size() elements), in place.
/// Plans are made at construction (FFTW_MEASURE/PATIENT overwrite the buffer: construct before filling).
/// FFTW's c2r is unnormalised: backward(forward(u)) = N u. T is double (fftw) or float (fftwf).
/// forward(b)/backward(b) execute the same plans on another buffer b of the same size and alignment
/// (any fftw_malloc'd or BasicAlignedBuffer storage), still in place. Planner::estimate plans are made with the
/// wisdom set aside (WisdomSetAside): the same plans in every process.
template <class T>
class BasicFftPair {
 public:
  BasicFftPair(const Grid& g, T* buffer, int threads, Planner planner);
  ~BasicFftPair();
  BasicFftPair(const BasicFftPair&) = delete;
  BasicFftPair& operator=(const BasicFftPair&) = delete;
  void forward();   ///< buffer (real, padded) -> spectrum (complex, (N_x/2+1) N_y N_z)
  void backward();  ///< spectrum -> buffer (real, padded; padding entries undefined)
  void forward(T* b);
  void backward(T* b);
  /// The spectrum of the plan buffer as interleaved (re, im) pairs.
  T* spectrum_data() { return buf_; }
  /// True when b can be passed to forward(b)/backward(b) (same SIMD alignment as the plan buffer).
  bool compatible(const T* b) const;
  /// Seconds spent planning (0 when the plans came from wisdom quickly).
  double planning_seconds() const { return plan_s_; }

 private:
  T* buf_;
  void* fwd_ = nullptr;
  void* bwd_ = nullptr;
  double plan_s_ = 0;
};

/// The double pair with the complex view the rest of the code uses.
class FftPair : public BasicFftPair<double> {
 public:
  using BasicFftPair<double>::BasicFftPair;
  using BasicFftPair<double>::forward;
  using BasicFftPair<double>::backward;
  fftw_complex* spectrum() { return reinterpret_cast<fftw_complex*>(spectrum_data()); }
};
using FftPairF = BasicFftPair<float>;

/// FFTW (double) wisdom as text (stored in checkpoints so that a restart plans exactly the same transforms).
std::string export_fft_wisdom();
void import_fft_wisdom(const std::string& text);

}  // namespace horizon::engine
