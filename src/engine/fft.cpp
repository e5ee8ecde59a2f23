// FFTW plan management (double and float): threads on the OpenMP pool, in-place r2c/c2r plans, on-disk wisdom keyed by size/precision/threads.
#include "horizon/engine/fft.hpp"

#include "horizon/core/limits.hpp"

#include <fmt/format.h>
#include <omp.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <mutex>
#include <new>
#include <optional>
#include <stdexcept>
#include <system_error>
#include <utility>

namespace horizon::engine {

// ---- aligned storage --------------------------------------------------------------------------------------
template <class T>
BasicAlignedBuffer<T>::BasicAlignedBuffer(std::int64_t n) : n_(n) {
  p_ = static_cast<T*>(fftw_malloc(sizeof(T) * std::size_t(std::max<std::int64_t>(n, 1))));
  if (!p_) throw std::bad_alloc();
  for (std::int64_t i = 0; i < n; ++i) p_[i] = T(0);
}
template <class T>
BasicAlignedBuffer<T>::~BasicAlignedBuffer() {
  release();
}
template <class T>
void BasicAlignedBuffer<T>::release() {
  if (p_) fftw_free(p_);
  p_ = nullptr;
  n_ = 0;
}
template <class T>
BasicAlignedBuffer<T>::BasicAlignedBuffer(BasicAlignedBuffer&& o) noexcept
    : p_(std::exchange(o.p_, nullptr)), n_(std::exchange(o.n_, 0)) {}
template <class T>
BasicAlignedBuffer<T>& BasicAlignedBuffer<T>::operator=(BasicAlignedBuffer&& o) noexcept {
  if (this != &o) {
    release();
    p_ = std::exchange(o.p_, nullptr);
    n_ = std::exchange(o.n_, 0);
  }
  return *this;
}
template class BasicAlignedBuffer<double>;
template class BasicAlignedBuffer<float>;

// ---- names and settings -----------------------------------------------------------------------------------
Planner parse_planner(const std::string& s) {
  if (s == "estimate") return Planner::estimate;
  if (s == "measure") return Planner::measure;
  if (s == "patient") return Planner::patient;
  throw std::invalid_argument("planner: expected estimate, measure or patient, got '" + s + "'");
}
const char* planner_name(Planner p) {
  return p == Planner::estimate ? "estimate" : p == Planner::measure ? "measure" : "patient";
}
const char* precision_name(Precision p) { return p == Precision::f64 ? "double" : "float"; }

int resolve_threads(int threads) { return capped_threads(threads); }

FftSettings& fft_settings() {
  static FftSettings s = [] {
    FftSettings d;
    if (const char* w = std::getenv("HORIZON_FFTW_WISDOM"); w && std::string(w) == "off") d.wisdom_cache = false;
    if (const char* w = std::getenv("HORIZON_FFTW_OMP"); w && std::string(w) == "0") d.fftw_on_openmp = false;
    return d;
  }();
  return s;
}

std::filesystem::path wisdom_dir() {
  if (const char* d = std::getenv("HORIZON_WISDOM_DIR"); d && *d) return d;
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) return std::filesystem::path(x) / "horizon";
  if (const char* h = std::getenv("HOME"); h && *h) return std::filesystem::path(h) / ".cache" / "horizon";
  return std::filesystem::temp_directory_path() / "horizon-cache";
}

std::filesystem::path wisdom_file(const Grid& g, Precision p, int threads) {
  std::string dims;
  for (int a = g.dim - 1; a >= 0; --a) dims += fmt::format("{}{}", dims.empty() ? "" : "x", g.cells[a]);
  return wisdom_dir() / fmt::format("fftw-wisdom-{}-{}-t{}.txt", precision_name(p), dims, resolve_threads(threads));
}

namespace {

std::mutex& planner_mutex() {
  static std::mutex m;
  return m;
}

// FFTW's parallel loops run as one OpenMP parallel-for: one pool of threads for FFTW and for our loops.
template <class Size>
void omp_spawn(void* (*work)(char*), char* jobdata, Size elsize, int njobs, void*) {
#pragma omp parallel for num_threads(njobs) schedule(static)
  for (int i = 0; i < njobs; ++i) work(jobdata + elsize * std::size_t(i));
}

// Precision traits: the fftw / fftwf entry points.
template <class T>
struct Fftw;
template <>
struct Fftw<double> {
  using plan = fftw_plan;
  using cplx = fftw_complex;
  static constexpr Precision precision = Precision::f64;
  static int init_threads() { return fftw_init_threads(); }
  static void set_callback() { fftw_threads_set_callback(omp_spawn<size_t>, nullptr); }
  static void nthreads(int n) { fftw_plan_with_nthreads(n); }
  static void timelimit(double t) { fftw_set_timelimit(t); }
  static plan r2c(int d, const int* n, double* b, unsigned f) { return fftw_plan_dft_r2c(d, n, b, reinterpret_cast<cplx*>(b), f); }
  static plan c2r(int d, const int* n, double* b, unsigned f) { return fftw_plan_dft_c2r(d, n, reinterpret_cast<cplx*>(b), b, f); }
  static void exec_r2c(void* p, double* b) { fftw_execute_dft_r2c(plan(p), b, reinterpret_cast<cplx*>(b)); }
  static void exec_c2r(void* p, double* b) { fftw_execute_dft_c2r(plan(p), reinterpret_cast<cplx*>(b), b); }
  static void destroy(void* p) { fftw_destroy_plan(plan(p)); }
  static int import_file(const char* f) { return fftw_import_wisdom_from_filename(f); }
  static int export_file(const char* f) { return fftw_export_wisdom_to_filename(f); }
  static char* export_string() { return fftw_export_wisdom_to_string(); }
  static int import_string(const char* s) { return fftw_import_wisdom_from_string(s); }
  static void forget() { fftw_forget_wisdom(); }
  static int alignment(const double* p) { return fftw_alignment_of(const_cast<double*>(p)); }
};
template <>
struct Fftw<float> {
  using plan = fftwf_plan;
  using cplx = fftwf_complex;
  static constexpr Precision precision = Precision::f32;
  static int init_threads() { return fftwf_init_threads(); }
  static void set_callback() { fftwf_threads_set_callback(omp_spawn<size_t>, nullptr); }
  static void nthreads(int n) { fftwf_plan_with_nthreads(n); }
  static void timelimit(double t) { fftwf_set_timelimit(t); }
  static plan r2c(int d, const int* n, float* b, unsigned f) { return fftwf_plan_dft_r2c(d, n, b, reinterpret_cast<cplx*>(b), f); }
  static plan c2r(int d, const int* n, float* b, unsigned f) { return fftwf_plan_dft_c2r(d, n, reinterpret_cast<cplx*>(b), b, f); }
  static void exec_r2c(void* p, float* b) { fftwf_execute_dft_r2c(plan(p), b, reinterpret_cast<cplx*>(b)); }
  static void exec_c2r(void* p, float* b) { fftwf_execute_dft_c2r(plan(p), reinterpret_cast<cplx*>(b), b); }
  static void destroy(void* p) { fftwf_destroy_plan(plan(p)); }
  static int import_file(const char* f) { return fftwf_import_wisdom_from_filename(f); }
  static int export_file(const char* f) { return fftwf_export_wisdom_to_filename(f); }
  static char* export_string() { return fftwf_export_wisdom_to_string(); }
  static int import_string(const char* s) { return fftwf_import_wisdom_from_string(s); }
  static void forget() { fftwf_forget_wisdom(); }
  static int alignment(const float* p) { return fftwf_alignment_of(const_cast<float*>(p)); }
};

template <class T>
void init_threads_once() {
  static std::once_flag once;
  std::call_once(once, [] {
    if (!Fftw<T>::init_threads()) throw std::runtime_error("fftw_init_threads failed");
    if (fft_settings().fftw_on_openmp) Fftw<T>::set_callback();
  });
}

// Writes the wisdom atomically (temporary file + rename); a failure to cache is not an error.
template <class T>
void save_wisdom(const std::filesystem::path& file) {
  std::error_code ec;
  std::filesystem::create_directories(file.parent_path(), ec);
  if (ec) return;
  auto tmp = file;
  tmp += fmt::format(".tmp{}", ::getpid());
  if (Fftw<T>::export_file(tmp.c_str())) std::filesystem::rename(tmp, file, ec);
  if (ec) std::filesystem::remove(tmp, ec);
}

}  // namespace

// ---- plans ------------------------------------------------------------------------------------------------
template <class T>
WisdomSetAside<T>::WisdomSetAside() {
  if (char* w = Fftw<T>::export_string()) {
    saved_ = w;
    std::free(w);
  }
  Fftw<T>::forget();
}

template <class T>
WisdomSetAside<T>::~WisdomSetAside() {
  Fftw<T>::forget();  // the estimate plans' own entries go; what was there before comes back
  if (!saved_.empty()) Fftw<T>::import_string(saved_.c_str());
}

template class WisdomSetAside<double>;
template class WisdomSetAside<float>;

template <class T>
BasicFftPair<T>::BasicFftPair(const Grid& g, T* buffer, int threads, Planner planner) : buf_(buffer) {
  using F = Fftw<T>;
  init_threads_once<T>();
  std::lock_guard<std::mutex> lock(planner_mutex());  // the FFTW planner is not thread-safe
  int n[3];
  for (int a = 0; a < g.dim; ++a) n[a] = int(g.cells[g.dim - 1 - a]);  // dims reversed: {Nz, Ny, Nx}
  unsigned flags = planner == Planner::estimate ? FFTW_ESTIMATE : planner == Planner::measure ? FFTW_MEASURE : FFTW_PATIENT;
  const FftSettings& s = fft_settings();
  const bool cache = s.wisdom_cache && planner != Planner::estimate;
  std::filesystem::path file;
  if (cache) {
    file = wisdom_file(g, F::precision, threads);
    std::error_code ec;
    if (std::filesystem::exists(file, ec)) F::import_file(file.c_str());
  }
  F::timelimit(planner != Planner::estimate && s.time_limit_s > 0 && g.nodes() >= s.large_plan_nodes ? s.time_limit_s
                                                                                                       : FFTW_NO_TIMELIMIT);
  F::nthreads(resolve_threads(threads));
  const auto t0 = std::chrono::steady_clock::now();
  typename F::plan f{}, b{};
  {
    std::optional<WisdomSetAside<T>> aside;
    if (planner == Planner::estimate) aside.emplace();
    f = F::r2c(g.dim, n, buf_, flags);
    b = F::c2r(g.dim, n, buf_, flags);
  }
  plan_s_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  F::timelimit(FFTW_NO_TIMELIMIT);
  fwd_ = reinterpret_cast<void*>(f);
  bwd_ = reinterpret_cast<void*>(b);
  if (!fwd_ || !bwd_) throw std::runtime_error("FFTW planning failed");
  if (cache && plan_s_ > 0.02) save_wisdom<T>(file);  // new plans were measured: keep them
}

template <class T>
BasicFftPair<T>::~BasicFftPair() {
  std::lock_guard<std::mutex> lock(planner_mutex());
  if (fwd_) Fftw<T>::destroy(fwd_);
  if (bwd_) Fftw<T>::destroy(bwd_);
}

template <class T>
void BasicFftPair<T>::forward() { Fftw<T>::exec_r2c(fwd_, buf_); }
template <class T>
void BasicFftPair<T>::backward() { Fftw<T>::exec_c2r(bwd_, buf_); }
template <class T>
void BasicFftPair<T>::forward(T* b) { Fftw<T>::exec_r2c(fwd_, b); }
template <class T>
void BasicFftPair<T>::backward(T* b) { Fftw<T>::exec_c2r(bwd_, b); }
template <class T>
bool BasicFftPair<T>::compatible(const T* b) const {
  return b && Fftw<T>::alignment(b) == Fftw<T>::alignment(buf_);
}

template class BasicFftPair<double>;
template class BasicFftPair<float>;

// ---- wisdom as text (checkpoints) -------------------------------------------------------------------------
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

}  // namespace horizon::engine
