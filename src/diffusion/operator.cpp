// FFT-convolution (eqs. 30, 34) and direct one-point-quadrature (eq. 28) peridynamic diffusion operators, each in the fewest passes.
#include "horizon/diffusion/operator.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "horizon/core/text.hpp"
#include "horizon/diffusion/nonlinear_terms.hpp"
#include "horizon/engine/node_function.hpp"

namespace horizon::diffusion {
namespace {

// f(row_begin, row_end) for every row of real nodes of a padded array, in parallel.
template <class F>
void for_rows(const Grid& g, int threads, F&& f) {
  const std::int64_t nx = g.cells[0], rows = g.cells[1] * g.cells[2], px = g.padded_x();
#pragma omp parallel for num_threads(threads) schedule(static)
  for (std::int64_t r = 0; r < rows; ++r) f(r * px, r * px + nx);
}

void zero_padding(const Grid& g, int threads, double* a) {
  const std::int64_t nx = g.cells[0], px = g.padded_x();
  for_rows(g, threads, [&](std::int64_t b, std::int64_t) {
    for (std::int64_t i = b + nx; i < b + px; ++i) a[i] = 0.0;
  });
}

// Passes over memory per apply (N-sized arrays; the FFTs themselves not counted):
//   linear:    1 (copy u into Lu) + 1 r2c + 1 spectral pass + 1 c2r, in place in Lu;
//   nonlinear: f, h evaluations (none for f or h = "u") + 1 input pass writing all convolution inputs
//              + per convolution (4, or 2 when f = h) r2c + spectral pass + c2r in place + 1 combining pass.
class FftOperator final : public Operator {
 public:
  FftOperator(const Grid& g, std::unique_ptr<Convolution> conv, const std::vector<double>& sym, double beta,
              double delta, double nu, std::optional<NonlinearSpec> nl, int threads)
      : g_(g), nu_(nu), threads_(resolve_threads(threads)), beta_(beta), conv_fft_(std::move(conv)) {
    const double inv_n = 1.0 / double(conv_fft_->global().nodes());
    mult_.resize(sym.size());
    if (nl) {
      same_ = text::same_expression(nl->f.text(), nl->h.text());
      const double s = same_ ? nu : 0.5 * nu;  // eq. 61 pairs the halves of eq. 34 when f = h
      for (std::size_t q = 0; q < sym.size(); ++q) mult_[q] = s * sym[q] * inv_n;
      f_.emplace(nl->f, g, delta, nu, threads);
      h_.emplace(nl->h, g, delta, nu, threads);
      const std::int64_t np = g.padded_size();
      if (!f_->is_identity_u()) fa_ = AlignedBuffer(np);
      if (!same_ && !h_->is_identity_u()) ha_ = AlignedBuffer(np);
      for (int c = 0; c < (same_ ? 2 : 4); ++c) conv_[c] = AlignedBuffer(np);
    } else {
      for (std::size_t q = 0; q < sym.size(); ++q) mult_[q] = nu * (sym[q] - beta_) * inv_n;  // -beta folded in
    }
  }

  double beta() const override { return beta_; }
  const Grid& grid() const override { return g_; }

  void apply(const double* u, double* Lu, double t) override {
    if (!f_) {
      // Lu = c2r(nu (dV mu_hat - beta)/N r2c(u)), in place in Lu when it is fftw-aligned.
      conv_fft_->convolve(u, Lu, mult_.data());
      zero_padding(g_, threads_, Lu);
      return;
    }
    const double* f = u;
    const double* h = u;
    if (!f_->is_identity_u()) {
      f_->evaluate(u, t, fa_.data());
      f = fa_.data();
    }
    if (same_) {
      h = f;
    } else if (!h_->is_identity_u()) {
      h_->evaluate(u, t, ha_.data());
      h = ha_.data();
    }
    double* c1 = conv_[0].data();
    double* c2 = conv_[1].data();
    if (same_) {
      // eq. 61 generalised: L u = nu dV { f [omega * (f u)] - f u (omega * f) }
      for_rows(g_, threads_, [&](std::int64_t lo, std::int64_t hi) {
        for (std::int64_t n = lo; n < hi; ++n) {
          c1[n] = f[n] * u[n];
          c2[n] = f[n];
        }
      });
      convolve(c1);
      convolve(c2);
      for_rows(g_, threads_, [&](std::int64_t lo, std::int64_t hi) {
        for (std::int64_t n = lo; n < hi; ++n) Lu[n] = nonlinear_same(f[n], u[n], c1[n], c2[n]);
      });
    } else {
      // eq. 34: (nu dV / 2) { f [omega*(h u)] - f u (omega*h) + h [omega*(f u)] - h u (omega*f) }
      double* c3 = conv_[2].data();
      double* c4 = conv_[3].data();
      for_rows(g_, threads_, [&](std::int64_t lo, std::int64_t hi) {
        for (std::int64_t n = lo; n < hi; ++n) {
          c1[n] = h[n] * u[n];
          c2[n] = h[n];
          c3[n] = f[n] * u[n];
          c4[n] = f[n];
        }
      });
      for (auto& c : conv_) convolve(c.data());  // four convolutions of eq. 34
      for_rows(g_, threads_, [&](std::int64_t lo, std::int64_t hi) {
        for (std::int64_t n = lo; n < hi; ++n) Lu[n] = nonlinear_pair(f[n], h[n], u[n], c1[n], c2[n], c3[n], c4[n]);
      });
    }
    zero_padding(g_, threads_, Lu);
  }

 private:
  // b <- c2r(mult r2c(b)) in place (b fftw-aligned, padded).
  void convolve(double* b) { conv_fft_->convolve(b, b, mult_.data()); }

  Grid g_;
  double nu_;
  int threads_;
  double beta_ = 0;
  std::unique_ptr<Convolution> conv_fft_;
  std::vector<double> mult_;
  bool same_ = false;
  std::optional<NodeFunction> f_, h_;
  AlignedBuffer fa_, ha_;
  AlignedBuffer conv_[4];
};

// Linear operator (eq. 30) with float transforms: u rounded row by row into a float buffer, fftwf r2c, the float
// multiplier nu (dV mu_hat - beta)/N, c2r, and the result widened into Lu (double, padding zeroed). Passes: one
// narrowing, one spectral (8-byte complex), one widening: half the bytes of the double pair. Serial only. The EC
// system's float field skips the narrowing and widening (apply_in_place; the buffer is then never allocated).
class FloatFftOperator final : public FloatFieldOperator {
 public:
  FloatFftOperator(const Grid& g, const Kernel& k, double nu, int threads, Planner planner)
      : g_(g), threads_(resolve_threads(threads)), beta_(discrete_beta(g, k)) {
    conv_ = make_serial_convolution<float>(g, threads, planner, true);  // plans first (in place on buf_ later)
    const std::vector<double> sym = kernel_symbol(g, k);  // dV mu_hat_k, computed in double
    const double inv_n = 1.0 / double(g.nodes());
    mult_.resize(sym.size());
    for (std::size_t q = 0; q < sym.size(); ++q) mult_[q] = float(nu * (sym[q] - beta_) * inv_n);
  }

  double beta() const override { return beta_; }
  const Grid& grid() const override { return g_; }

  void apply(const double* u, double* Lu, double) override {
    if (buf_.size() == 0) buf_ = AlignedBufferF(g_.padded_size());  // callers with a float field never need it
    float* b = buf_.data();
    for_rows(g_, threads_, [&](std::int64_t lo, std::int64_t hi) {
      for (std::int64_t n = lo; n < hi; ++n) b[n] = float(u[n]);
    });
    conv_->convolve(b, b, mult_.data());
    const std::int64_t pad = g_.padded_x() - g_.cells[0];
    for_rows(g_, threads_, [&](std::int64_t lo, std::int64_t hi) {
      for (std::int64_t n = lo; n < hi; ++n) Lu[n] = double(b[n]);
      for (std::int64_t n = hi; n < hi + pad; ++n) Lu[n] = 0.0;
    });
  }
  void apply_in_place(float* U) override { conv_->convolve(U, U, mult_.data()); }

 private:
  Grid g_;
  int threads_;
  double beta_;
  std::unique_ptr<BasicConvolution<float>> conv_;
  AlignedBufferF buf_;
  std::vector<float> mult_;
};

// ---- direct (meshfree) operator ---------------------------------------------------------------------------

constexpr int kChunk = 256;  // nodes of a row processed together (accumulators stay in L1)

// acc[i] += sum_o w[o] src[o][i], i < len: the vectorisable inner loop (AVX2/FMA clone where available).
__attribute__((target_clones("arch=x86-64-v3", "default"))) void stencil_chunk(double* __restrict acc,
                                                                               const double* const* src,
                                                                               const double* w, std::size_t no,
                                                                               int len) {
  for (std::size_t o = 0; o < no; ++o) {
    const double* __restrict s = src[o];
    const double wo = w[o];
#pragma omp simd
    for (int i = 0; i < len; ++i) acc[i] += wo * s[i];
  }
}

// The one-point quadrature of eq. 28 with the family precomputed once as the paper's meshfree code does:
// offsets (dx, dy, dz) with mu != 0 (the node itself excluded) and their weights mu dV. Per apply: one pass
// builds x-halo copies of the arrays (periodic wrap, so that the inner loop is contiguous), then for each
// row chunk and family offset one contiguous multiply-add. Linear: Lu = nu (sum_o w_o u_{n+o} - W u_n),
// W = sum_o w_o. Nonlinear (eq. 13): the bond (u_m - u_n)(f_n h_m + f_m h_n)/2 summed as four stencils.
class DirectOperator final : public Operator {
 public:
  DirectOperator(const Grid& g, const Kernel& k, double nu, std::optional<NonlinearSpec> nl, int threads)
      : g_(g), nu_(nu), threads_(resolve_threads(threads)) {
    std::vector<double> mu = sample_kernel(g, k);
    beta_ = discrete_beta(g, k);
    for (std::int64_t l = 0; l < g.cells[2]; ++l)
      for (std::int64_t j = 0; j < g.cells[1]; ++j)
        for (std::int64_t i = 0; i < g.cells[0]; ++i) {
          double w = mu[std::size_t(g.padded_index(i, j, l))];
          if (w == 0.0 || (i == 0 && j == 0 && l == 0)) continue;
          auto off = [&](int a, std::int64_t q) { return q <= g.cells[a] / 2 ? q : q - g.cells[a]; };
          offs_.push_back({off(0, i), off(1, j), off(2, l)});
          w_.push_back(w * g.cell_volume());
          mx_ = std::max<std::int64_t>(mx_, std::abs(offs_.back()[0]));
        }
    wsum_ = 0;
    for (double w : w_) wsum_ += w;
    ex_ = g.cells[0] + 2 * mx_;
    const std::int64_t rows = g.cells[1] * g.cells[2];
    const int arrays = nl ? 4 : 1;
    for (int a = 0; a < arrays; ++a) ext_[a].assign(std::size_t(ex_ * rows), 0.0);
    if (nl) {
      f_.emplace(nl->f, g, k.delta(), nu, threads);
      h_.emplace(nl->h, g, k.delta(), nu, threads);
      fa_ = AlignedBuffer(g.padded_size());
      ha_ = AlignedBuffer(g.padded_size());
    }
  }

  double beta() const override { return beta_; }
  const Grid& grid() const override { return g_; }
  /// Family size (offsets with mu != 0, the node itself excluded).
  std::size_t family() const { return offs_.size(); }

  void apply(const double* u, double* Lu, double t) override {
    const std::int64_t nx = g_.cells[0], ny = g_.cells[1], nz = g_.cells[2], px = g_.padded_x();
    const bool nl = f_.has_value();
    const double* f = nullptr;
    const double* h = nullptr;
    if (nl) {
      f_->evaluate(u, t, fa_.data());
      h_->evaluate(u, t, ha_.data());
      f = fa_.data();
      h = ha_.data();
    }
    // Halo copies: linear ext0 = u; nonlinear ext = (h u, h, f u, f).
    const std::int64_t rows = ny * nz, mx = mx_, ex = ex_;
#pragma omp parallel for num_threads(threads_) schedule(static)
    for (std::int64_t r = 0; r < rows; ++r) {
      const std::int64_t b = r * px;
      for (std::int64_t q = -mx; q < nx + mx; ++q) {
        const std::int64_t i = ((q % nx) + nx) % nx;
        const std::size_t e = std::size_t(r * ex + mx + q);
        if (!nl) {
          ext_[0][e] = u[b + i];
        } else {
          ext_[0][e] = h[b + i] * u[b + i];
          ext_[1][e] = h[b + i];
          ext_[2][e] = f[b + i] * u[b + i];
          ext_[3][e] = f[b + i];
        }
      }
    }
    const std::size_t no = offs_.size();
    const int arrays = nl ? 4 : 1;
#pragma omp parallel num_threads(threads_)
    {
      std::vector<const double*> src(no * std::size_t(arrays));
      alignas(64) double acc[4][kChunk];
#pragma omp for schedule(static)
      for (std::int64_t r = 0; r < rows; ++r) {
        const std::int64_t j = r % ny, l = r / ny;
        for (std::size_t o = 0; o < no; ++o) {
          const auto& d = offs_[o];
          const std::int64_t jj = ((j + d[1]) % ny + ny) % ny, ll = ((l + d[2]) % nz + nz) % nz;
          const std::int64_t base = (ll * ny + jj) * ex + mx + d[0];
          for (int a = 0; a < arrays; ++a) src[std::size_t(a) * no + o] = ext_[a].data() + base;
        }
        const std::int64_t n0 = r * px;
        for (std::int64_t i0 = 0; i0 < nx; i0 += kChunk) {
          const int len = int(std::min<std::int64_t>(kChunk, nx - i0));
          std::vector<const double*>& s = src;
          for (int a = 0; a < arrays; ++a) {
            std::fill(acc[a], acc[a] + len, 0.0);
            // Shift this chunk's source pointers by i0 on the fly.
            chunk(acc[a], s.data() + std::size_t(a) * no, no, i0, len);
          }
          for (int i = 0; i < len; ++i) {
            const std::int64_t n = n0 + i0 + i;
            if (!nl)
              Lu[n] = nu_ * (acc[0][i] - wsum_ * u[n]);
            else
              Lu[n] = 0.5 * nu_ * nonlinear_pair(f[n], h[n], u[n], acc[0][i], acc[1][i], acc[2][i], acc[3][i]);
          }
        }
      }
    }
    zero_padding(g_, threads_, Lu);
  }

 private:
  void chunk(double* acc, const double* const* src, std::size_t no, std::int64_t i0, int len) const {
    // Block the family so that the shifted pointer table stays small and in L1.
    constexpr std::size_t kBlock = 64;
    const double* p[kBlock];
    for (std::size_t o0 = 0; o0 < no; o0 += kBlock) {
      const std::size_t nb = std::min(kBlock, no - o0);
      for (std::size_t q = 0; q < nb; ++q) p[q] = src[o0 + q] + i0;
      stencil_chunk(acc, p, w_.data() + o0, nb, len);
    }
  }

  Grid g_;
  double nu_;
  int threads_;
  double beta_ = 0, wsum_ = 0;
  std::vector<std::array<std::int64_t, 3>> offs_;
  std::vector<double> w_;
  std::int64_t mx_ = 0, ex_ = 0;
  std::vector<double> ext_[4];
  std::optional<NodeFunction> f_, h_;
  AlignedBuffer fa_, ha_;
};

}  // namespace

std::unique_ptr<Operator> make_fft_operator(const Grid& g, const Kernel& k, double nu,
                                            std::optional<NonlinearSpec> nonlinear, int threads, Planner planner) {
  auto conv = make_serial_convolution<double>(g, threads, planner);  // plan before any array is filled
  const std::vector<double> sym = kernel_symbol(g, k);               // dV mu_hat_k
  return std::make_unique<FftOperator>(g, std::move(conv), sym, discrete_beta(g, k), k.delta(), nu, std::move(nonlinear),
                                       threads);
}

std::unique_ptr<FloatFieldOperator> make_float_fft_operator(const Grid& g, const Kernel& k, double nu, int threads,
                                                            Planner planner) {
  return std::make_unique<FloatFftOperator>(g, k, nu, threads, planner);
}

std::unique_ptr<Operator> make_fft_operator(const Grid& local, std::unique_ptr<Convolution> conv,
                                            const std::vector<double>& symbol, double beta, double delta, double nu,
                                            std::optional<NonlinearSpec> nonlinear, int threads) {
  return std::make_unique<FftOperator>(local, std::move(conv), symbol, beta, delta, nu, std::move(nonlinear), threads);
}

std::unique_ptr<Operator> make_direct_operator(const Grid& g, const Kernel& k, double nu,
                                               std::optional<NonlinearSpec> nonlinear, int threads) {
  return std::make_unique<DirectOperator>(g, k, nu, std::move(nonlinear), threads);
}

}  // namespace horizon::diffusion
