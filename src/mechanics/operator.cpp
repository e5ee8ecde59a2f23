// The mechanics force density, strain energy density and Fourier preconditioner as FFT convolutions (any decomposition).
#include "horizon/mechanics/operator.hpp"

#include <Eigen/Dense>
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <type_traits>

#include <omp.h>

#include "horizon/core/errors.hpp"
#include "horizon/engine/cuda_convolution.hpp"

namespace horizon::mechanics {
namespace {

// Minimum-image displacement of global node index i from node 0 along axis a.
double offset(const Grid& g, int a, std::int64_t i) {
  const std::int64_t n = g.cells[std::size_t(a)];
  return double(i <= n / 2 ? i : i - n) * g.spacing[std::size_t(a)];
}

// The quadrature weight w of a bond of length r (0 outside the horizon and at r = 0).
double bond_weight(const MechanicsSpec& s, double r) {
  const double d = s.delta;
  if (r == 0.0 || r > d * (1 + 1e-12)) return 0.0;
  if (s.material.trapezoid && std::abs(r - d) <= 1e-9 * d) return 0.5;
  return 1.0;
}

// Fills the owned padded array `out` (part of `global`) with k(xi) at the periodic offset of every node; padding 0.
template <class F>
void sample(const Grid& global, const Grid& part, double* out, F&& k) {
  const std::int64_t px = part.padded_x();
  for (std::int64_t l = 0; l < part.cells[2]; ++l) {
    const double z = global.dim > 2 ? offset(global, 2, part.first[2] + l) : 0.0;
    for (std::int64_t j = 0; j < part.cells[1]; ++j) {
      const double y = global.dim > 1 ? offset(global, 1, part.first[1] + j) : 0.0;
      const std::int64_t row = part.padded_index(0, j, l);
      for (std::int64_t i = 0; i < part.cells[0]; ++i) {
        const double x = offset(global, 0, part.first[0] + i);
        out[row + i] = k(std::array<double, 3>{x, y, z});
      }
      for (std::int64_t i = part.cells[0]; i < px; ++i) out[row + i] = 0.0;
    }
  }
}

// f(std::integral_constant<int, n>{}) for the run-time n = 1, 2 or 3, and f(std::bool_constant<b>{}) for a run-time b:
// the compiled passes below chosen at run time.
template <class F>
void with_count(int n, F&& f) {
  if (n == 1) f(std::integral_constant<int, 1>{});
  else if (n == 2) f(std::integral_constant<int, 2>{});
  else f(std::integral_constant<int, 3>{});
}
template <class F>
void with_flag(bool b, F&& f) {
  if (b) f(std::true_type{});
  else f(std::false_type{});
}

int sym_index(int dim_, int i, int j) {
  if (i > j) std::swap(i, j);
  // (0,0) (0,1) (0,2) (1,1) (1,2) (2,2) for d = 3; (0,0) (0,1) (1,1) for d = 2.
  int k = 0;
  for (int a = 0; a < i; ++a) k += dim_ - a;
  return k + (j - i);
}

}  // namespace

// The operator in the precision T of its FFT path (double, or float with double symbols rounded once, the spectral
// combination in float and double accumulation in every pointwise pass); the state (u, f, W, lambda) is double either way.
class Operator::Impl {
 public:
  virtual ~Impl() = default;
  virtual void set_mask(const double* lambda) = 0;
  virtual void force_and_energy(const ConstFields& u, const Fields& f, double* W, const RowHook* hook) = 0;
  virtual void precondition(const ConstFields& r, const Fields& z) = 0;
  virtual double max_frequency(double rho) = 0;
  virtual void bond_count(const double* lambda, double* out) = 0;
  const double* lambda_ = nullptr;
  std::vector<std::vector<double>> csym_;  // d(d+1)/2 real symbols of C_ij, scaled by 1/N (double)
  double beta_ = 0, kappa0_ = 0, fft_seconds_ = 0;
  std::int64_t forward_ = 0, backward_ = 0;
};

namespace {

template <class T>
class FftOperator final : public Operator::Impl {
 public:
  FftOperator(const MechanicsSpec& spec, const engine::Decomposition& decomposition, int threads);
  void set_mask(const double* lambda) override;
  void force_and_energy(const ConstFields& u, const Fields& f, double* W, const RowHook* hook) override;
  void precondition(const ConstFields& r, const Fields& z) override;
  double max_frequency(double rho) override;
  void bond_count(const double* lambda, double* out) override;

 private:
  using Buffer = engine::BasicAlignedBuffer<T>;
  // The stages of force_and_energy: S_j = FFT(lambda u_j); theta and FFT(lambda theta) (state-based); S_i <- the
  // C-weighted sums, in place (+ the theta term when fused); P = sum_ij C_ij * (lambda u_i u_j) for W; f (and W) pointwise; the
  // alpha lambda A_i * (lambda theta) term added to f when W was wanted.
  void lambda_u_spectra(const ConstFields& u);
  T* dilatation(const ConstFields& u);
  void combine(const T* Th, bool fuse_theta);
  template <int D, bool Fuse>
  void combine_pass(const T* Th);
  T* energy_products(const ConstFields& u);
  template <int NG, bool First>
  void accumulate_products(T* acc, T* const* Y, const T* const* M, const double* w) const;
  void pointwise(const ConstFields& u, const Fields& f, double* W, const T* P, const RowHook* hook);
  template <int D, bool SB, bool WithW>
  void pointwise_pass(const ConstFields& u, const Fields& f, double* W, const T* P, const RowHook* hook);
  void add_theta_force(const Fields& f, const T* Th);
  void forward(const T* in, T* spec);
  void backward(T* spec, T* out);
  void kernel_symbols();
  int idx(int i, int j) const;
  // The symbols in the FFT path's precision (for T = double: the double symbols themselves).
  const T* C(int p) const;
  const T* A(int i) const;
  // body(b, e) on the index range [b, e) of every live row (in parallel); the `zero` arrays (T and double) set to 0 on
  // the dead rows, where every product with lambda vanishes; then `hook` (if any) on every row, live or dead.
  template <class Body>
  void rows_pass(Body&& body, std::array<T*, 3> zero, std::array<double*, 4> zero_d = {},
                 const RowHook* hook = nullptr) const;

  const MechanicsSpec& spec_;
  const engine::Decomposition& decomp_;
  int dim_, threads_;
  std::unique_ptr<engine::BasicConvolution<T>> conv_;
  Grid owned_;
  std::int64_t off_ = 0, np_ = 0, ns_ = 0;
  std::vector<std::vector<double>> asym_;  // d imaginary symbols of A_i (state-based), scaled by 1/N
  std::vector<double> osym_;               // horizon indicator symbol (damage counts), scaled by 1/N
  std::vector<std::vector<T>> csym_t_, asym_t_;  // float copies (T = float only)
  std::vector<Buffer> S_, T_;              // spectra: d inputs, d outputs (+1 scratch)
  std::vector<Buffer> B_;                  // d(d+1)/2 fields C_ij * lambda
  std::vector<Buffer> a_;                  // d fields A_i * lambda (state-based)
  Buffer theta_;
  std::vector<std::int64_t> live_rows_, dead_rows_;  // owned rows (j + ny l) with / without a node of lambda != 0
  std::array<double*, 4> zeroed_ = {};  // the f and W arrays set to 0 on the dead rows of the current mask
  std::vector<double> c0_;                 // the k = 0 symbols of C_ij (scaled)
};

}  // namespace

template <class T>
int FftOperator<T>::idx(int i, int j) const { return sym_index(dim_, i, j); }

template <class T>
const T* FftOperator<T>::C(int p) const {
  if constexpr (std::is_same_v<T, double>) return csym_[std::size_t(p)].data();
  else return csym_t_[std::size_t(p)].data();
}

template <class T>
const T* FftOperator<T>::A(int i) const {
  if constexpr (std::is_same_v<T, double>) return asym_[std::size_t(i)].data();
  else return asym_t_[std::size_t(i)].data();
}

template <class T>
FftOperator<T>::FftOperator(const MechanicsSpec& spec, const engine::Decomposition& decomposition, int threads)
    : spec_(spec), decomp_(decomposition), dim_(spec.dim()), threads_(threads) {
  if (spec.backend == engine::Backend::cuda) {
    // cuFFT on the device, host arrays in the serial layout (the decomposition is serial); stub without CUDA.
    conv_ = engine::make_cuda_convolution<T>(decomp_.owned());
  } else if constexpr (std::is_same_v<T, double>) {
    conv_ = decomp_.convolution(threads, spec.planner, false);
  } else {
    if (decomp_.name() != "serial") throw RuntimeError("precision: float runs on the cpu and cuda backends only");
    conv_ = engine::make_serial_convolution<float>(decomp_.owned(), threads, spec.planner);
  }
  owned_ = decomp_.owned();
  off_ = decomp_.offset();
  np_ = owned_.padded_size();
  ns_ = conv_->spectral_size();
  const std::int64_t sv = conv_->spectrum_values();
  const int extra = spec.state_based() ? 2 : 1;  // lambda theta (state-based), one product/scratch spectrum
  for (int j = 0; j < dim_ + extra; ++j) S_.emplace_back(sv);
  for (int i = 0; i < dim_; ++i) T_.emplace_back(sv);
  for (int p = 0; p < dim_ * (dim_ + 1) / 2; ++p) B_.emplace_back(np_);
  if (spec.state_based()) {
    for (int i = 0; i < dim_; ++i) a_.emplace_back(np_);
    theta_ = Buffer(np_);
  }
  kernel_symbols();
}

template <class T>
void FftOperator<T>::kernel_symbols() {
  const Grid& G = decomp_.global();
  // Symbols are computed in double (for float: by a double plan made for this, then rounded once).
  std::unique_ptr<engine::Convolution> dconv;
  if constexpr (!std::is_same_v<T, double>)
    dconv = engine::make_serial_convolution<double>(G, threads_, engine::Planner::estimate, true);
  engine::Convolution& cv = [&]() -> engine::Convolution& {
    if constexpr (std::is_same_v<T, double>) return *conv_;
    else return *dconv;
  }();
  const double dv = G.cell_volume(), scale = dv / double(G.nodes());
  const double c = spec_.k.c;
  const int d = dim_;
  csym_.assign(std::size_t(d * (d + 1) / 2), {});
  for (int i = 0; i < d; ++i)
    for (int j = i; j < d; ++j) {
      auto s = cv.transform_real([&](double* b) {
        sample(G, owned_, b, [&](const std::array<double, 3>& x) {
          double r2 = 0;
          for (int a = 0; a < d; ++a) r2 += x[std::size_t(a)] * x[std::size_t(a)];
          const double r = std::sqrt(r2), w = bond_weight(spec_, r);
          return w == 0.0 ? 0.0 : c * w / r * x[std::size_t(i)] * x[std::size_t(j)] / r2;
        });
      });
      for (double& v : s) v *= scale;
      csym_[std::size_t(idx(i, j))] = std::move(s);
    }
  if (spec_.state_based()) {
    asym_.assign(std::size_t(d), {});
    for (int i = 0; i < d; ++i) {
      auto s = cv.transform_imag([&](double* b) {
        sample(G, owned_, b, [&](const std::array<double, 3>& x) {
          double r2 = 0;
          for (int a = 0; a < d; ++a) r2 += x[std::size_t(a)] * x[std::size_t(a)];
          const double r = std::sqrt(r2), w = bond_weight(spec_, r);
          return w == 0.0 ? 0.0 : w / r * x[std::size_t(i)];
        });
      });
      for (double& v : s) v *= scale;
      asym_[std::size_t(i)] = std::move(s);
    }
  }
  osym_ = cv.transform_real([&](double* b) {
    sample(G, owned_, b, [&](const std::array<double, 3>& x) {
      double r2 = 0;
      for (int a = 0; a < d; ++a) r2 += x[std::size_t(a)] * x[std::size_t(a)];
      return bond_weight(spec_, std::sqrt(r2)) > 0 ? 1.0 : 0.0;
    });
  });
  for (double& v : osym_) v *= scale;
  // beta = C_11 * 1 on the full lattice = the k = 0 symbol of C_11 (held by rank 0 in every layout).
  double b0 = 0;
  if (decomp_.reduction().root() && !csym_[0].empty()) b0 = csym_[0][0] * double(G.nodes());
  beta_ = decomp_.reduction().sum(b0);
  if constexpr (!std::is_same_v<T, double>) {
    for (const auto& v : csym_) csym_t_.emplace_back(v.begin(), v.end());
    for (const auto& v : asym_) asym_t_.emplace_back(v.begin(), v.end());
  }
}

template <class T>
void FftOperator<T>::forward(const T* in, T* spec) {
  const auto t0 = std::chrono::steady_clock::now();
  conv_->forward(in, spec);
  fft_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ++forward_;
}

template <class T>
void FftOperator<T>::backward(T* spec, T* out) {
  const auto t0 = std::chrono::steady_clock::now();
  conv_->backward(spec, out);
  fft_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ++backward_;
}

template <class T>
void FftOperator<T>::set_mask(const double* lambda) {
  lambda_ = lambda;
  zeroed_ = {};
  // Rows of the owned box with a bonded node (live) and without (dead: every product with lambda is 0 there).
  live_rows_.clear();
  dead_rows_.clear();
  {
    const std::int64_t nx = owned_.cells[0], px = owned_.padded_x(), rows = owned_.cells[1] * owned_.cells[2];
    for (std::int64_t r = 0; r < rows; ++r) {
      const double* l = lambda + off_ + r * px;
      (std::any_of(l, l + nx, [](double v) { return v != 0.0; }) ? live_rows_ : dead_rows_).push_back(r);
    }
  }
  const std::int64_t ns = ns_;
  T* L = S_[0].data();
  std::transform(lambda + off_, lambda + off_ + np_, L, [](double v) { return T(v); });
  forward(L, L);
  T* t = T_[0].data();
  for (int i = 0; i < dim_; ++i)
    for (int j = i; j < dim_; ++j) {
      const T* m = C(idx(i, j));
#pragma omp parallel for num_threads(threads_) schedule(static)
      for (std::int64_t k = 0; k < ns; ++k) {
        t[2 * k] = m[k] * L[2 * k];
        t[2 * k + 1] = m[k] * L[2 * k + 1];
      }
      backward(t, t);
      std::copy(t, t + np_, B_[std::size_t(idx(i, j))].data());
    }
  if (spec_.state_based())
    for (int i = 0; i < dim_; ++i) {
      const T* s = A(i);
#pragma omp parallel for num_threads(threads_) schedule(static)
      for (std::int64_t k = 0; k < ns; ++k) {  // correlation with an odd kernel: multiplier -i s
        t[2 * k] = s[k] * L[2 * k + 1];
        t[2 * k + 1] = -s[k] * L[2 * k];
      }
      backward(t, t);
      std::copy(t, t + np_, a_[std::size_t(i)].data());
    }
}

template <class T>
template <class Body>
void FftOperator<T>::rows_pass(Body&& body, std::array<T*, 3> zero, std::array<double*, 4> zero_d,
                               const RowHook* hook) const {
  const std::int64_t nx = owned_.cells[0], px = owned_.padded_x();
  const std::int64_t nl = std::int64_t(live_rows_.size()), nd = std::int64_t(dead_rows_.size());
#pragma omp parallel num_threads(threads_)
  {
#pragma omp for schedule(static) nowait
    for (std::int64_t k = 0; k < nl; ++k) {
      const std::int64_t b = live_rows_[std::size_t(k)] * px;
      body(b, b + nx);
      if (hook) (*hook)(omp_get_thread_num(), off_ + b, off_ + b + nx);
    }
#pragma omp for schedule(static)
    for (std::int64_t k = 0; k < nd; ++k) {
      const std::int64_t b = dead_rows_[std::size_t(k)] * px;
      for (T* z : zero)
        if (z) std::fill(z + b, z + b + nx, T(0));
      for (double* z : zero_d)
        if (z) std::fill(z + b, z + b + nx, 0.0);
      if (hook) (*hook)(omp_get_thread_num(), off_ + b, off_ + b + nx);
    }
  }
}

template <class T>
void FftOperator<T>::force_and_energy(const ConstFields& u, const Fields& f, double* W, const RowHook* hook) {
  if (!lambda_) throw std::logic_error("Operator::force before set_mask");
  const bool sb = spec_.state_based();
  lambda_u_spectra(u);
  T* Th = sb ? dilatation(u) : nullptr;
  combine(Th, sb && !W);
  const T* P = W ? energy_products(u) : nullptr;
  const bool late = W && sb;  // f is final only after add_theta_force
  pointwise(u, f, W, P, late ? nullptr : hook);
  if (late) {
    add_theta_force(f, Th);
    if (hook) rows_pass([](std::int64_t, std::int64_t) {}, {nullptr, nullptr, nullptr}, {}, hook);
  }
}

// S_j = FFT(lambda u_j): the products for every j in one pass, then the forward transforms.
template <class T>
void FftOperator<T>::lambda_u_spectra(const ConstFields& u) {
  const int d = dim_;
  const double* lam = lambda_ + off_;
  T* Sp[3] = {S_[0].data(), d > 1 ? S_[1].data() : nullptr, d > 2 ? S_[2].data() : nullptr};
  const double* up[3] = {u[0] + off_, d > 1 ? u[1] + off_ : nullptr, d > 2 ? u[2] + off_ : nullptr};
  rows_pass([&](std::int64_t b, std::int64_t e) {
    for (int j = 0; j < d; ++j) {
      T* sj = Sp[j];
      const double* uj = up[j];
      for (std::int64_t i = b; i < e; ++i) sj[i] = T(lam[i] * uj[i]);
    }
  }, {Sp[0], Sp[1], Sp[2]});
  for (int j = 0; j < d; ++j) forward(Sp[j], Sp[j]);
}

// theta = (d/m) lambda [sum_j A_j * (lambda u_j) - sum_j a_j u_j] into theta_; returns FFT(lambda theta) (in S_d).
template <class T>
T* FftOperator<T>::dilatation(const ConstFields& u) {
  const int d = dim_;
  const std::int64_t ns = ns_, off = off_;
  const double* lam = lambda_ + off;
  T* t = T_[0].data();
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (std::int64_t k = 0; k < ns; ++k) {
    double re = 0, im = 0;
    for (int j = 0; j < d; ++j) {
      const double s = A(j)[k];
      const T* S = S_[std::size_t(j)].data();
      re += s * S[2 * k + 1];
      im -= s * S[2 * k];
    }
    t[2 * k] = T(re);
    t[2 * k + 1] = T(im);
  }
  backward(t, t);
  T* Th = S_[std::size_t(d)].data();
  T* th = theta_.data();
  const double c = double(d) / spec_.k.m;
  rows_pass([&](std::int64_t b, std::int64_t e) {
    for (std::int64_t i = b; i < e; ++i) {
      double v = t[i];
      for (int j = 0; j < d; ++j) v -= a_[std::size_t(j)][i] * u[std::size_t(j)][off + i];
      th[i] = T(c * lam[i] * v);
      Th[i] = T(lam[i] * th[i]);
    }
  }, {th, Th, nullptr});
  forward(Th, Th);
  return Th;
}

// S_i <- sum_j C_ij S_j (+ alpha A_i * (lambda theta) when fuse_theta), all i in one pass over the spectrum and in place,
// then the backward transforms: S_i (i < d) holds G_i (+ the theta term) on the real nodes.
template <class T>
void FftOperator<T>::combine(const T* Th, bool fuse_theta) {
  with_count(dim_, [&](auto D) {
    with_flag(fuse_theta, [&](auto F) { this->template combine_pass<decltype(D)::value, decltype(F)::value>(Th); });
  });
  for (int i = 0; i < dim_; ++i) backward(S_[std::size_t(i)].data(), S_[std::size_t(i)].data());
}

// The pass of combine() for a fixed dimension (loops unrolled, the symbol pointers in registers, vectorised over k).
template <class T>
template <int D, bool Fuse>
void FftOperator<T>::combine_pass(const T* Th) {
  const std::int64_t ns = ns_;
  const T alpha = T(spec_.k.alpha);  // in T: float runs combine float spectra in float
  T* Sp[D];
  const T* Cm[D][D];
  const T* As[D];
  for (int i = 0; i < D; ++i) {
    Sp[i] = S_[std::size_t(i)].data();
    As[i] = Fuse ? A(i) : nullptr;
    for (int j = 0; j < D; ++j) Cm[i][j] = C(idx(i, j));
  }
#pragma omp parallel for simd num_threads(threads_) schedule(static)
  for (std::int64_t k = 0; k < ns; ++k) {
    T sr[D], si[D], tr[D], ti[D];
    for (int j = 0; j < D; ++j) {
      sr[j] = Sp[j][2 * k];
      si[j] = Sp[j][2 * k + 1];
    }
    for (int i = 0; i < D; ++i) {
      T re = 0, im = 0;
      for (int j = 0; j < D; ++j) {
        const T m = Cm[i][j][k];
        re += m * sr[j];
        im += m * si[j];
      }
      if constexpr (Fuse) {
        const T a = alpha * As[i][k];
        re += a * Th[2 * k + 1];
        im -= a * Th[2 * k];
      }
      tr[i] = re;
      ti[i] = im;
    }
    for (int i = 0; i < D; ++i) {  // in place: the lines just read take the result (no write-allocate of a third set)
      Sp[i][2 * k] = T(tr[i]);
      Sp[i][2 * k + 1] = T(ti[i]);
    }
  }
}

// P = sum_ij C_ij * (lambda u_i u_j) (for W) on the real nodes: T_ and the scratch spectrum hold up to
// three products at a time, formed in one pass and combined into the first spectrum in one pass over the spectrum.
template <class T>
T* FftOperator<T>::energy_products(const ConstFields& u) {
  const int d = dim_;
  const double* lam = lambda_ + off_;
  const bool sb = spec_.state_based();
  std::vector<T*> spare;  // not G_i (S_0..S_d-1) nor lambda theta's spectrum (S_d, state-based)
  for (auto& t : T_) spare.push_back(t.data());
  for (int j = sb ? d + 1 : d; j < int(S_.size()); ++j) spare.push_back(S_[std::size_t(j)].data());
  T* acc = spare[0];
  const int G = std::min(3, int(spare.size()) - 1);
  std::vector<std::array<int, 2>> pairs;
  for (int i = 0; i < d; ++i)
    for (int j = i; j < d; ++j) pairs.push_back({i, j});
  for (std::size_t p0 = 0; p0 < pairs.size(); p0 += std::size_t(G)) {
    const int ng = int(std::min(std::size_t(G), pairs.size() - p0));
    T* Y[3] = {};
    const double* Ui[3] = {};
    const double* Uj[3] = {};
    const T* M[3] = {};
    double w[3] = {};
    for (int g = 0; g < ng; ++g) {
      const auto [i, j] = pairs[p0 + std::size_t(g)];
      Y[g] = spare[std::size_t(1 + g)];
      Ui[g] = u[std::size_t(i)] + off_;
      Uj[g] = u[std::size_t(j)] + off_;
      M[g] = C(idx(i, j));
      w[g] = i == j ? 1.0 : 2.0;
    }
    rows_pass([&](std::int64_t b, std::int64_t e) {
      for (int g = 0; g < ng; ++g)
        for (std::int64_t q = b; q < e; ++q) Y[g][q] = T(lam[q] * Ui[g][q] * Uj[g][q]);
    }, {Y[0], Y[1], Y[2]});
    for (int g = 0; g < ng; ++g) forward(Y[g], Y[g]);
    const bool first = p0 == 0;
    with_count(ng, [&](auto G) {
      with_flag(first, [&](auto F) {
        this->template accumulate_products<decltype(G)::value, decltype(F)::value>(acc, Y, M, w);
      });
    });
  }
  backward(acc, acc);
  return acc;
}

// acc (=|+=) sum_g w_g M_g Y_g over the spectrum, for NG products (unrolled, vectorised over k).
template <class T>
template <int NG, bool First>
void FftOperator<T>::accumulate_products(T* acc, T* const* Y, const T* const* M, const double* w) const {
  const std::int64_t ns = ns_;
  const T* y[NG];
  const T* m[NG];
  double wg[NG];
  for (int g = 0; g < NG; ++g) {
    y[g] = Y[g];
    m[g] = M[g];
    wg[g] = w[g];
  }
#pragma omp parallel for simd num_threads(threads_) schedule(static)
  for (std::int64_t k = 0; k < ns; ++k) {
    double re = 0, im = 0;
    for (int g = 0; g < NG; ++g) {
      re += wg[g] * double(m[g][k]) * double(y[g][2 * k]);
      im += wg[g] * double(m[g][k]) * double(y[g][2 * k + 1]);
    }
    if constexpr (First) {
      acc[2 * k] = T(re);
      acc[2 * k + 1] = T(im);
    } else {
      acc[2 * k] = T(double(acc[2 * k]) + re);
      acc[2 * k + 1] = T(double(acc[2 * k + 1]) + im);
    }
  }
}

// The pointwise pass: f_i = lambda (T_i - sum_j B_ij u_j) + alpha lambda theta a_i; W (when wanted, from P); 0 on the
// dead rows.
template <class T>
void FftOperator<T>::pointwise(const ConstFields& u, const Fields& f, double* W, const T* P, const RowHook* hook) {
  const bool sb = spec_.state_based();
  with_count(dim_, [&](auto D) {
    with_flag(sb, [&](auto SB) {
      with_flag(W != nullptr, [&](auto WW) {
        this->template pointwise_pass<decltype(D)::value, decltype(SB)::value, decltype(WW)::value>(u, f, W, P, hook);
      });
    });
  });
}

// The pass of pointwise() for a fixed dimension, model and output (loops unrolled, vectorised along the row).
template <class T>
template <int D, bool SB, bool WithW>
void FftOperator<T>::pointwise_pass(const ConstFields& u, const Fields& f, double* W, const T* P,
                                    const RowHook* hook) {
  const std::int64_t off = off_;
  const double* lam = lambda_ + off;
  const double alpha = spec_.k.alpha;
  const double wth = SB ? alpha * spec_.k.m / (2.0 * D) : 0.0;
  const T* Bp[D][D];
  const T* Tp[D];  // G_i (combine)
  const double* up[D];
  double* fp[D];
  const T* ap[D];
  for (int i = 0; i < D; ++i) {
    for (int j = 0; j < D; ++j) Bp[i][j] = B_[std::size_t(idx(i, j))].data();
    Tp[i] = S_[std::size_t(i)].data();
    up[i] = u[std::size_t(i)] + off;
    fp[i] = f[std::size_t(i)] + off;
    ap[i] = SB ? a_[std::size_t(i)].data() : nullptr;
  }
  const T* th = SB ? theta_.data() : nullptr;
  double* Wp = WithW ? W + off : nullptr;
  std::array<double*, 4> zero = {nullptr, nullptr, nullptr, Wp};  // f and W on the dead rows
  for (int i = 0; i < D; ++i) zero[std::size_t(i)] = fp[i];
  if (zero == zeroed_) zero = {};  // still 0 there since the last call (same arrays, same mask)
  else zeroed_ = zero;
  rows_pass([&](std::int64_t b, std::int64_t e) {
#pragma omp simd
    for (std::int64_t q = b; q < e; ++q) {
      const double l = lam[q];
      double uq[D];
      for (int j = 0; j < D; ++j) uq[j] = up[j][q];
      double uG = 0, uBu = 0;
      for (int i = 0; i < D; ++i) {
        double bu = 0;
        for (int j = 0; j < D; ++j) bu += double(Bp[i][j][q]) * uq[j];
        const double g = double(Tp[i][q]);
        double fi = l * (g - bu);
        if constexpr (SB) fi += alpha * l * double(th[q]) * double(ap[i][q]);
        fp[i][q] = fi;
        uG += uq[i] * g;
        uBu += uq[i] * bu;
      }
      if constexpr (WithW)
        Wp[q] = 0.25 * l * (double(P[q]) - 2.0 * uG + uBu) + (SB ? wth * double(th[q]) * double(th[q]) : 0.0);
    }
  }, {nullptr, nullptr, nullptr}, zero, hook);
}

// f_i += alpha lambda A_i * (lambda theta): the term kept out of T_i when W was wanted (T_i's G_i enters W alone).
template <class T>
void FftOperator<T>::add_theta_force(const Fields& f, const T* Th) {
  const std::int64_t ns = ns_;
  const double* lam = lambda_ + off_;
  const double alpha = spec_.k.alpha;
  T* t = T_[0].data();
  for (int i = 0; i < dim_; ++i) {
#pragma omp parallel for num_threads(threads_) schedule(static)
    for (std::int64_t k = 0; k < ns; ++k) {
      const double s = alpha * A(i)[k];
      t[2 * k] = T(s * Th[2 * k + 1]);
      t[2 * k + 1] = T(-s * Th[2 * k]);
    }
    backward(t, t);
    double* fi = f[std::size_t(i)] + off_;
    rows_pass([&](std::int64_t b, std::int64_t e) {
      for (std::int64_t q = b; q < e; ++q) fi[q] += lam[q] * double(t[q]);
    }, {nullptr, nullptr, nullptr});
  }
}

template <class T>
void FftOperator<T>::bond_count(const double* lambda, double* out) {
  zeroed_ = {};
  T* s = S_[0].data();
  std::transform(lambda + off_, lambda + off_ + np_, s, [](double v) { return T(v); });
  forward(s, s);
  const double* m = osym_.data();
  for (std::int64_t k = 0; k < ns_; ++k) {
    s[2 * k] = T(s[2 * k] * m[k]);
    s[2 * k + 1] = T(s[2 * k + 1] * m[k]);
  }
  backward(s, s);
  const std::int64_t nx = owned_.cells[0], px = owned_.padded_x(), rows = owned_.cells[1] * owned_.cells[2];
  for (std::int64_t r = 0; r < rows; ++r)
    for (std::int64_t q = r * px; q < r * px + nx; ++q) out[off_ + q] = s[q];
}

namespace {

// K(k) of the periodic lattice at spectral entry k (unscaled units).
Eigen::Matrix3d stiffness(const std::vector<std::vector<double>>& csym, const std::vector<std::vector<double>>& asym,
                          const std::vector<double>& c0, int d, double N, double alpha_dm, std::int64_t k,
                          const std::function<int(int, int)>& idx) {
  Eigen::Matrix3d K = Eigen::Matrix3d::Zero();
  for (int i = 0; i < d; ++i)
    for (int j = 0; j < d; ++j) {
      const int p = idx(i, j);
      K(i, j) = N * (c0[std::size_t(p)] - csym[std::size_t(p)][std::size_t(k)]);
      if (!asym.empty()) K(i, j) += alpha_dm * N * N * asym[std::size_t(i)][std::size_t(k)] * asym[std::size_t(j)][std::size_t(k)];
    }
  return K;
}

}  // namespace

template <class T>
double FftOperator<T>::max_frequency(double rho) {
  const int d = dim_;
  const double N = double(decomp_.global().nodes());
  std::vector<double> c0(csym_.size(), 0.0);  // the k = 0 symbols (rank 0 holds k = 0)
  if (decomp_.reduction().root())
    for (std::size_t p = 0; p < csym_.size(); ++p) c0[p] = csym_[p][0];
  decomp_.reduction().sum(c0.data(), c0.size());
  const double adm = spec_.state_based() ? spec_.k.alpha * double(d) / spec_.k.m : 0.0;
  auto id = [&](int i, int j) { return idx(i, j); };
  double lmax = 0, kmin = 1e300;
#pragma omp parallel for num_threads(threads_) reduction(max : lmax) reduction(min : kmin) schedule(static)
  for (std::int64_t k = 0; k < ns_; ++k) {
    Eigen::Matrix3d K = stiffness(csym_, asym_, c0, d, N, adm, k, id);
    double e = 0;
    if (d == 1) {
      e = K(0, 0);
    } else {
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
      es.computeDirect(K, Eigen::EigenvaluesOnly);
      e = es.eigenvalues().maxCoeff();
    }
    lmax = std::max(lmax, e);
    for (int i = 0; i < d; ++i)
      if (K(i, i) > 1e-12 * std::abs(beta_) * 3) kmin = std::min(kmin, K(i, i));
  }
  lmax = decomp_.reduction().max(lmax);
  kappa0_ = -decomp_.reduction().max(-kmin);
  c0_ = c0;
  return std::sqrt(std::max(lmax, 0.0) / rho);
}

template <class T>
void FftOperator<T>::precondition(const ConstFields& r, const Fields& z) {
  zeroed_ = {};  // z may be a force array of the next call
  const int d = dim_;
  if (c0_.empty()) max_frequency(1.0);
  const double N = double(decomp_.global().nodes());
  const std::int64_t nx = owned_.cells[0], px = owned_.padded_x(), rows = owned_.cells[1] * owned_.cells[2];
  for (int j = 0; j < d; ++j) {
    T* s = S_[std::size_t(j)].data();
    const double* rj = r[std::size_t(j)] + off_;
    for (std::int64_t row = 0; row < rows; ++row)
      for (std::int64_t q = row * px; q < row * px + nx; ++q) s[q] = T(rj[q]);
    forward(s, s);
  }
  const double adm = spec_.state_based() ? spec_.k.alpha * double(d) / spec_.k.m : 0.0;
  auto id = [&](int i, int j) { return idx(i, j); };
  const double k0 = kappa0_;
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (std::int64_t k = 0; k < ns_; ++k) {
    Eigen::Matrix3d K = stiffness(csym_, asym_, c0_, d, N, adm, k, id);
    for (int i = 0; i < d; ++i) K(i, i) += k0;
    for (int i = d; i < 3; ++i) K(i, i) = 1.0;
    const Eigen::Matrix3d Ki = K.inverse() / N;
    double re[3] = {0, 0, 0}, im[3] = {0, 0, 0};
    for (int j = 0; j < d; ++j) {
      re[j] = S_[std::size_t(j)][2 * k];
      im[j] = S_[std::size_t(j)][2 * k + 1];
    }
    for (int i = 0; i < d; ++i) {
      double a = 0, b = 0;
      for (int j = 0; j < d; ++j) {
        a += Ki(i, j) * re[j];
        b += Ki(i, j) * im[j];
      }
      T_[std::size_t(i)][2 * k] = T(a);
      T_[std::size_t(i)][2 * k + 1] = T(b);
    }
  }
  for (int i = 0; i < d; ++i) {
    T* t = T_[std::size_t(i)].data();
    backward(t, t);
    double* zi = z[std::size_t(i)] + off_;
    for (std::int64_t row = 0; row < rows; ++row)
      for (std::int64_t q = row * px; q < row * px + nx; ++q) zi[q] = t[q];
  }
}

Operator::Operator(const MechanicsSpec& spec, const engine::Decomposition& decomposition, int threads)
    : dim_(spec.dim()), threads_(threads), precision_(spec.precision) {
  if (precision_ == engine::Precision::f32) impl_ = std::make_unique<FftOperator<float>>(spec, decomposition, threads);
  else impl_ = std::make_unique<FftOperator<double>>(spec, decomposition, threads);
}

Operator::~Operator() = default;

void Operator::set_mask(const double* lambda) { impl_->set_mask(lambda); }
const double* Operator::mask() const { return impl_->lambda_; }
void Operator::force(const ConstFields& u, const Fields& f, const RowHook* hook) {
  impl_->force_and_energy(u, f, nullptr, hook);
}
void Operator::force_and_energy(const ConstFields& u, const Fields& f, double* W, const RowHook* hook) {
  impl_->force_and_energy(u, f, W, hook);
}
void Operator::precondition(const ConstFields& r, const Fields& z) { impl_->precondition(r, z); }
double Operator::max_frequency(double rho) { return impl_->max_frequency(rho); }
double Operator::kappa0() const { return impl_->kappa0_; }
double Operator::fft_pairs() const { return double(impl_->forward_) / 2.0 + double(impl_->backward_) / 2.0; }
std::int64_t Operator::forward_count() const { return impl_->forward_; }
std::int64_t Operator::backward_count() const { return impl_->backward_; }
double Operator::fft_seconds() const { return impl_->fft_seconds_; }
void Operator::bond_count(const double* lambda, double* out) { impl_->bond_count(lambda, out); }
const std::vector<double>& Operator::symbol(int i, int j) const { return impl_->csym_[std::size_t(sym_index(dim_, i, j))]; }
double Operator::beta() const { return impl_->beta_; }

void direct_force(const MechanicsSpec& s, const Grid& g, const double* lambda, const ConstFields& u, const Fields& f) {
  const int d = g.dim;
  std::array<std::int64_t, 3> R{0, 0, 0};
  for (int a = 0; a < d; ++a) R[std::size_t(a)] = std::int64_t(std::ceil(s.delta / g.spacing[std::size_t(a)])) + 1;
  const double dv = g.cell_volume(), c = s.k.c, alpha = s.k.alpha;
  const bool sb = s.state_based();
  auto wrap = [&](std::int64_t i, int a) {
    const std::int64_t n = g.cells[std::size_t(a)];
    return ((i % n) + n) % n;
  };
  struct Bond {
    std::int64_t di, dj, dl;
    double xi[3];
    double w;  // omega
  };
  std::vector<Bond> bonds;
  for (std::int64_t l = -R[2]; l <= R[2]; ++l)
    for (std::int64_t j = -R[1]; j <= R[1]; ++j)
      for (std::int64_t i = -R[0]; i <= R[0]; ++i) {
        Bond b{i, j, l, {double(i) * g.spacing[0], d > 1 ? double(j) * g.spacing[1] : 0.0,
                         d > 2 ? double(l) * g.spacing[2] : 0.0}, 0.0};
        const double r = std::sqrt(b.xi[0] * b.xi[0] + b.xi[1] * b.xi[1] + b.xi[2] * b.xi[2]);
        const double w = bond_weight(s, r);
        if (w == 0.0) continue;
        b.w = w / r;
        bonds.push_back(b);
      }
  std::vector<double> theta(std::size_t(g.padded_size()), 0.0);
  auto nb = [&](std::int64_t i, std::int64_t j, std::int64_t l, const Bond& b) {
    return g.padded_index(wrap(i + b.di, 0), d > 1 ? wrap(j + b.dj, 1) : 0, d > 2 ? wrap(l + b.dl, 2) : 0);
  };
  if (sb)
    for (std::int64_t l = 0; l < g.cells[2]; ++l)
      for (std::int64_t j = 0; j < g.cells[1]; ++j)
        for (std::int64_t i = 0; i < g.cells[0]; ++i) {
          const std::int64_t n = g.padded_index(i, j, l);
          if (lambda[n] == 0.0) continue;
          double t = 0;
          for (const Bond& b : bonds) {
            const std::int64_t m = nb(i, j, l, b);
            for (int a = 0; a < d; ++a) t += lambda[m] * b.w * b.xi[a] * (u[std::size_t(a)][m] - u[std::size_t(a)][n]) * dv;
          }
          theta[std::size_t(n)] = double(d) / s.k.m * t;
        }
  for (std::int64_t l = 0; l < g.cells[2]; ++l)
    for (std::int64_t j = 0; j < g.cells[1]; ++j)
      for (std::int64_t i = 0; i < g.cells[0]; ++i) {
        const std::int64_t n = g.padded_index(i, j, l);
        double fi[3] = {0, 0, 0};
        if (lambda[n] != 0.0)
          for (const Bond& b : bonds) {
            const std::int64_t m = nb(i, j, l, b);
            if (lambda[m] == 0.0) continue;
            double r2 = 0, xe = 0;
            for (int a = 0; a < d; ++a) {
              r2 += b.xi[a] * b.xi[a];
              xe += b.xi[a] * (u[std::size_t(a)][m] - u[std::size_t(a)][n]);
            }
            for (int a = 0; a < d; ++a) {
              fi[a] += lambda[m] * c * b.w * b.xi[a] * xe / r2 * dv;
              if (sb) fi[a] += lambda[m] * alpha * b.w * b.xi[a] * (theta[std::size_t(n)] + theta[std::size_t(m)]) * dv;
            }
          }
        for (int a = 0; a < d; ++a) f[std::size_t(a)][n] = lambda[n] * fi[a];
      }
}

}  // namespace horizon::mechanics
