// FFT-convolution (eqs. 30, 34) and direct one-point-quadrature (eq. 28) peridynamic diffusion operators.
#include "horizon/diffusion/operator.hpp"

#include <cmath>

#include "horizon/diffusion/node_function.hpp"

namespace horizon::diffusion {
namespace {

std::string trimmed(const std::string& s) {
  auto b = s.find_first_not_of(" \t\r\n");
  auto e = s.find_last_not_of(" \t\r\n");
  return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}

// Loops over the real nodes of a padded array, row by row, in parallel.
template <class F>
void for_nodes(const Grid& g, int threads, F&& f) {
  const std::int64_t nx = g.cells[0], rows = g.cells[1] * g.cells[2], px = g.padded_x();
#pragma omp parallel for num_threads(threads) schedule(static)
  for (std::int64_t r = 0; r < rows; ++r)
    for (std::int64_t i = 0; i < nx; ++i) f(r * px + i);
}

void zero_padding(const Grid& g, double* a) {
  const std::int64_t nx = g.cells[0], rows = g.cells[1] * g.cells[2], px = g.padded_x();
  for (std::int64_t r = 0; r < rows; ++r)
    for (std::int64_t i = nx; i < px; ++i) a[r * px + i] = 0.0;
}

class FftOperator final : public Operator {
 public:
  FftOperator(const Grid& g, const Kernel& k, double nu, std::optional<NonlinearSpec> nl, int threads, Planner planner)
      : g_(g), nu_(nu), threads_(resolve_threads(threads)), buf_(g.padded_size()),
        fft_(g, buf_.data(), threads, planner) {  // plan before any array is filled
    beta_ = discrete_beta(g, k);
    // Real kernel spectrum, pre-scaled by Delta V / N (FFTW's c2r is unnormalised).
    std::vector<double> mu = sample_kernel(g, k);
    for (std::int64_t n = 0; n < g.padded_size(); ++n) buf_[n] = mu[n];
    fft_.forward();
    sym_.resize(std::size_t(g.spectral_size()));
    const double scale = g.cell_volume() / double(g.nodes());
    for (std::int64_t n = 0; n < g.spectral_size(); ++n) sym_[std::size_t(n)] = fft_.spectrum()[n][0] * scale;
    if (nl) {
      same_ = trimmed(nl->f.text()) == trimmed(nl->h.text());
      f_.emplace(nl->f, g, k.delta(), nu, threads);
      h_.emplace(nl->h, g, k.delta(), nu, threads);
      fa_ = AlignedBuffer(g.padded_size());
      ha_ = AlignedBuffer(g.padded_size());
      t1_ = AlignedBuffer(g.padded_size());
      c1_ = AlignedBuffer(g.padded_size());
      c2_ = AlignedBuffer(g.padded_size());
      if (!same_) {
        c3_ = AlignedBuffer(g.padded_size());
        c4_ = AlignedBuffer(g.padded_size());
      }
    }
  }

  double beta() const override { return beta_; }
  const Grid& grid() const override { return g_; }

  void apply(const double* u, double* Lu, double t) override {
    if (!f_) {
      convolve(u, Lu, nu_);
      const double nb = nu_ * beta_;
      for_nodes(g_, threads_, [&](std::int64_t n) { Lu[n] -= nb * u[n]; });
      zero_padding(g_, Lu);
      return;
    }
    f_->evaluate(u, t, fa_.data());
    if (!same_) h_->evaluate(u, t, ha_.data());
    const double* f = fa_.data();
    const double* h = same_ ? fa_.data() : ha_.data();
    double* p = t1_.data();
    if (same_) {
      // eq. 61 generalised: L u = nu dV { f [omega * (f u)] - f u (omega * f) }  (the halves of eq. 34 pair up)
      for_nodes(g_, threads_, [&](std::int64_t n) { p[n] = f[n] * u[n]; });
      convolve(p, c1_.data(), nu_);
      convolve(f, c2_.data(), nu_);
      const double* a = c1_.data();
      const double* b = c2_.data();
      for_nodes(g_, threads_, [&](std::int64_t n) { Lu[n] = f[n] * a[n] - f[n] * u[n] * b[n]; });
    } else {
      // eq. 34: (nu dV / 2) { f [omega*(h u)] - f u (omega*h) + h [omega*(f u)] - h u (omega*f) }
      for_nodes(g_, threads_, [&](std::int64_t n) { p[n] = h[n] * u[n]; });
      convolve(p, c1_.data(), 0.5 * nu_);
      convolve(h, c2_.data(), 0.5 * nu_);
      for_nodes(g_, threads_, [&](std::int64_t n) { p[n] = f[n] * u[n]; });
      convolve(p, c3_.data(), 0.5 * nu_);
      convolve(f, c4_.data(), 0.5 * nu_);
      const double *a = c1_.data(), *b = c2_.data(), *c = c3_.data(), *d = c4_.data();
      for_nodes(g_, threads_, [&](std::int64_t n) {
        Lu[n] = f[n] * a[n] - f[n] * u[n] * b[n] + h[n] * c[n] - h[n] * u[n] * d[n];
      });
    }
    zero_padding(g_, Lu);
  }

 private:
  // out = scale * dV * (omega *_T in)  (eq. 29), out's padding undefined.
  void convolve(const double* in, double* out, double scale) {
    double* b = buf_.data();
    for_nodes(g_, threads_, [&](std::int64_t n) { b[n] = in[n]; });
    fft_.forward();
    fftw_complex* c = fft_.spectrum();
    const std::int64_t ns = g_.spectral_size();
    const double* s = sym_.data();
#pragma omp parallel for num_threads(threads_) schedule(static)
    for (std::int64_t k = 0; k < ns; ++k) {
      const double m = scale * s[k];
      c[k][0] *= m;
      c[k][1] *= m;
    }
    fft_.backward();
    for_nodes(g_, threads_, [&](std::int64_t n) { out[n] = b[n]; });
  }

  Grid g_;
  double nu_;
  int threads_;
  double beta_ = 0;
  AlignedBuffer buf_;
  FftPair fft_;
  std::vector<double> sym_;
  bool same_ = false;
  std::optional<NodeFunction> f_, h_;
  AlignedBuffer fa_, ha_, t1_, c1_, c2_, c3_, c4_;
};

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
          if (w == 0.0) continue;
          auto off = [&](int a, std::int64_t q) { return q <= g.cells[a] / 2 ? q : q - g.cells[a]; };
          offs_.push_back({off(0, i), off(1, j), off(2, l)});
          w_.push_back(w * g.cell_volume());
        }
    if (nl) {
      f_.emplace(nl->f, g, k.delta(), nu, threads);
      h_.emplace(nl->h, g, k.delta(), nu, threads);
      fa_ = AlignedBuffer(g.padded_size());
      ha_ = AlignedBuffer(g.padded_size());
    }
  }

  double beta() const override { return beta_; }
  const Grid& grid() const override { return g_; }

  void apply(const double* u, double* Lu, double t) override {
    const double* f = nullptr;
    const double* h = nullptr;
    if (f_) {
      f_->evaluate(u, t, fa_.data());
      h_->evaluate(u, t, ha_.data());
      f = fa_.data();
      h = ha_.data();
    }
    const std::int64_t nx = g_.cells[0], ny = g_.cells[1], nz = g_.cells[2];
    const std::size_t no = offs_.size();
#pragma omp parallel for num_threads(threads_) schedule(static) collapse(2)
    for (std::int64_t l = 0; l < nz; ++l)
      for (std::int64_t j = 0; j < ny; ++j)
        for (std::int64_t i = 0; i < nx; ++i) {
          const std::int64_t n = g_.padded_index(i, j, l);
          double s = 0;
          for (std::size_t o = 0; o < no; ++o) {
            const auto& d = offs_[o];
            std::int64_t ii = (i + d[0]) % nx, jj = (j + d[1]) % ny, ll = (l + d[2]) % nz;
            if (ii < 0) ii += nx;
            if (jj < 0) jj += ny;
            if (ll < 0) ll += nz;
            const std::int64_t m = g_.padded_index(ii, jj, ll);
            double bond = w_[o] * (u[m] - u[n]);
            if (f) bond *= 0.5 * (f[n] * h[m] + f[m] * h[n]);
            s += bond;
          }
          Lu[n] = nu_ * s;
        }
    zero_padding(g_, Lu);
  }

 private:
  Grid g_;
  double nu_;
  int threads_;
  double beta_ = 0;
  std::vector<std::array<std::int64_t, 3>> offs_;
  std::vector<double> w_;
  std::optional<NodeFunction> f_, h_;
  AlignedBuffer fa_, ha_;
};

}  // namespace

std::unique_ptr<Operator> make_fft_operator(const Grid& g, const Kernel& k, double nu,
                                            std::optional<NonlinearSpec> nonlinear, int threads, Planner planner) {
  return std::make_unique<FftOperator>(g, k, nu, std::move(nonlinear), threads, planner);
}

std::unique_ptr<Operator> make_direct_operator(const Grid& g, const Kernel& k, double nu,
                                               std::optional<NonlinearSpec> nonlinear, int threads) {
  return std::make_unique<DirectOperator>(g, k, nu, std::move(nonlinear), threads);
}

}  // namespace horizon::diffusion
