// FFTW plan management: threads initialised once, in-place r2c/c2r plans on the padded layout, wisdom export.
#include "horizon/diffusion/fft.hpp"

#include <omp.h>

#include <cstdlib>
#include <mutex>
#include <new>
#include <stdexcept>
#include <utility>

namespace horizon::diffusion {

AlignedBuffer::AlignedBuffer(std::int64_t n) : n_(n) {
  p_ = static_cast<double*>(fftw_malloc(sizeof(double) * std::size_t(std::max<std::int64_t>(n, 1))));
  if (!p_) throw std::bad_alloc();
  for (std::int64_t i = 0; i < n; ++i) p_[i] = 0.0;
}
AlignedBuffer::~AlignedBuffer() {
  if (p_) fftw_free(p_);
}
AlignedBuffer::AlignedBuffer(AlignedBuffer&& o) noexcept : p_(std::exchange(o.p_, nullptr)), n_(std::exchange(o.n_, 0)) {}
AlignedBuffer& AlignedBuffer::operator=(AlignedBuffer&& o) noexcept {
  if (this != &o) {
    if (p_) fftw_free(p_);
    p_ = std::exchange(o.p_, nullptr);
    n_ = std::exchange(o.n_, 0);
  }
  return *this;
}

int resolve_threads(int threads) { return threads > 0 ? threads : std::max(1, omp_get_num_procs()); }

namespace {
std::mutex& planner_mutex() {
  static std::mutex m;
  return m;
}
void init_threads_once() {
  static std::once_flag once;
  std::call_once(once, [] {
    if (!fftw_init_threads()) throw std::runtime_error("fftw_init_threads failed");
  });
}
}  // namespace

FftPair::FftPair(const Grid& g, double* buffer, int threads, Planner planner) : buf_(buffer) {
  init_threads_once();
  std::lock_guard<std::mutex> lock(planner_mutex());  // the FFTW planner is not thread-safe
  int n[3];
  for (int a = 0; a < g.dim; ++a) n[a] = int(g.cells[g.dim - 1 - a]);  // dims reversed: {Nz, Ny, Nx}
  unsigned flags = planner == Planner::measure ? FFTW_MEASURE : FFTW_ESTIMATE;
  fftw_plan_with_nthreads(resolve_threads(threads));
  fwd_ = fftw_plan_dft_r2c(g.dim, n, buf_, spectrum(), flags);
  bwd_ = fftw_plan_dft_c2r(g.dim, n, spectrum(), buf_, flags);
  if (!fwd_ || !bwd_) throw std::runtime_error("FFTW planning failed");
}

FftPair::~FftPair() {
  std::lock_guard<std::mutex> lock(planner_mutex());
  if (fwd_) fftw_destroy_plan(fwd_);
  if (bwd_) fftw_destroy_plan(bwd_);
}

void FftPair::forward() { fftw_execute(fwd_); }
void FftPair::backward() { fftw_execute(bwd_); }

std::string export_fft_wisdom() {
  std::lock_guard<std::mutex> lock(planner_mutex());
  char* s = fftw_export_wisdom_to_string();
  std::string out = s ? s : "";
  std::free(s);
  return out;
}

void import_fft_wisdom(const std::string& text) {
  if (text.empty()) return;
  std::lock_guard<std::mutex> lock(planner_mutex());
  fftw_import_wisdom_from_string(text.c_str());
}

}  // namespace horizon::diffusion
