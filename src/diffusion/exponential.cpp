// The rational (CF) exponential integrator for the linear EC system: complex shifted GMRES solves with a periodic preconditioner.
#include "horizon/diffusion/exponential.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "horizon/core/errors.hpp"
#include "horizon/diffusion/ec_system.hpp"
#include "horizon/engine/krylov.hpp"

namespace horizon::diffusion {

const CfApproximation& cf_approximation(int degree) {
  for (const CfApproximation& a : cf_table())
    if (a.degree == degree) return a;
  throw std::out_of_range(fmt::format("no CF approximation of degree {}", degree));
}

namespace {

using cplx = std::complex<double>;

// Inverse of the periodic operator h L_periodic - w on a pair (x, y) = Re, Im of a complex Omega vector, in the
// real block form M = [[s - a, b], [-b, s - a]], s_k = -h nu (beta - mu_hat_k), w = a + ib:
//   M^{-1} = [[s - a, -b], [b, s - a]] / ((s - a)^2 + b^2),
// the inputs extended by OmegaField (solver.preconditioner) and the outputs restricted to Omega.
// Cost: two r2c, two c2r.
class ComplexShiftPreconditioner {
 public:
  explicit ComplexShiftPreconditioner(DiffusionSystem& sys)
      : sys_(sys), threads_(sys.threads()), conv_(sys.convolution(true)), field_(sys),
        in_place_(sys.decomposition().name() == "serial"), dk_(periodic_decay_rates(sys)) {
    const std::int64_t ns = conv_->spectrum_values();
    sx_ = AlignedBuffer(ns);
    sy_ = AlignedBuffer(ns);
    if (!in_place_) {
      fx_ = AlignedBuffer(sys.local().padded_size());
      fy_ = AlignedBuffer(sys.local().padded_size());
    }
  }

  void set_shift(double h, cplx w) {
    h_ = h;
    w_ = w;
  }

  // (zx, zy) <- M^{-1} (vx, vy); Omega vectors of n values each.
  void apply(const double* vx, const double* vy, double* zx, double* zy) {
    load(vx, sx_, fx_);
    load(vy, sy_, fy_);
    const std::int64_t ns = conv_->spectral_size();
    const double inv_n = 1.0 / double(sys_.global().nodes()), a = w_.real(), b = w_.imag(), h = h_;
    const double* d = dk_.data();
    double* X = sx_.data();
    double* Y = sy_.data();
#pragma omp parallel for simd num_threads(threads_) schedule(static)
    for (std::int64_t q = 0; q < ns; ++q) {
      const double sa = -h * d[q] - a, den = inv_n / (sa * sa + b * b), ma = sa * den, mb = b * den;
      const double xr = X[2 * q], xi = X[2 * q + 1], yr = Y[2 * q], yi = Y[2 * q + 1];
      X[2 * q] = ma * xr - mb * yr;
      X[2 * q + 1] = ma * xi - mb * yi;
      Y[2 * q] = mb * xr + ma * yr;
      Y[2 * q + 1] = mb * xi + ma * yi;
    }
    store(sx_, fx_, zx);
    store(sy_, fy_, zy);
  }

 private:
  // r2c of the field of v (0 outside Omega) into the spectrum array s (serial: s is the in-place real array too).
  void load(const double* v, AlignedBuffer& s, AlignedBuffer& f) {
    double* b = in_place_ ? s.data() : f.data();
    field_.load(v, b);
    conv_->forward(b + sys_.offset(), s.data());
  }
  void store(AlignedBuffer& s, AlignedBuffer& f, double* z) {
    double* b = in_place_ ? s.data() : f.data();
    conv_->backward(s.data(), b + sys_.offset());
    field_.store(b, z);
  }

  DiffusionSystem& sys_;
  int threads_;
  std::unique_ptr<Convolution> conv_;
  OmegaField field_;
  bool in_place_;           // serial: the spectrum arrays double as the real arrays (offset 0)
  std::vector<double> dk_;  // periodic_decay_rates
  AlignedBuffer sx_, sy_, fx_, fy_;
  double h_ = 0;
  cplx w_{0, 0};
};

}  // namespace

struct RationalExponential::Impl {
  Impl(EcSystem& s, int degree, const KrylovSettings& k)
      : sys(s), pc(s.system()), cf(cf_approximation(degree)), krylov(k), gmres(2 * s.size(), k, s.threads(), s.reduction()),
        b(2 * s.size()), z(cf.poles.size(), std::vector<double>(2 * s.size(), 0.0)) {}

  // z (2n: Re, Im) <- (hJ - w)^{-1} b by GMRES in the real block form; z holds the initial guess.
  void solve(double h, cplx w, double* zv) {
    const std::int64_t n = std::int64_t(sys.size());
    const int th = sys.threads();
    const double a = w.real(), bi = w.imag();
    pc.set_shift(h, w);
    auto A = [&](const double* v, double* y) {
      const double* vx = v;
      const double* vy = v + n;
      sys.jacobian(vx, y);
      sys.jacobian(vy, y + n);
#pragma omp parallel for simd num_threads(th) schedule(static)
      for (std::int64_t i = 0; i < n; ++i) {
        const double jx = y[i], jy = y[n + i];
        y[i] = h * jx - a * vx[i] + bi * vy[i];
        y[n + i] = h * jy - a * vy[i] - bi * vx[i];
      }
    };
    auto M = [&](const double* v, double* y) { pc.apply(v, v + n, y, y + n); };
    const KrylovResult r = gmres.solve(A, M, b.data(), zv, krylov.tol);
    ++solves;
    total += r.iterations;
    max_its = std::max(max_its, r.iterations);
    max_res = std::max(max_res, r.relative_residual);
    if (!r.converged)
      throw RuntimeError(fmt::format("exponential: GMRES did not converge for the pole {:.4g}{:+.4g}i in {} iterations "
                                     "(relative residual {:.3e} > solver.tol {:.3e}); raise solver.max_iterations or "
                                     "solver.restart, or reduce time.dt",
                                     w.real(), w.imag(), r.iterations, r.relative_residual, krylov.tol));
  }

  EcSystem& sys;
  ComplexShiftPreconditioner pc;
  const CfApproximation& cf;
  KrylovSettings krylov;
  Gmres gmres;
  std::vector<double> b;
  std::vector<std::vector<double>> z;  // per pole: the last solution (Re, Im), the next warm start
  long long solves = 0, total = 0;
  int max_its = 0;
  double max_res = 0;
};

RationalExponential::RationalExponential(EcSystem& sys, int degree, const KrylovSettings& krylov)
    : p_(std::make_unique<Impl>(sys, degree, krylov)) {}
RationalExponential::~RationalExponential() = default;

void RationalExponential::jump(const double* x, const double* f, double h, double* o, bool warm) {
  Impl& m = *p_;
  const std::int64_t n = std::int64_t(m.sys.size());
  const int th = m.sys.threads();
  const double rinf = m.cf.r_inf;
#pragma omp parallel for simd num_threads(th) schedule(static)
  for (std::int64_t i = 0; i < n; ++i) o[i] = rinf * x[i];
  for (std::size_t j = 0; j < m.cf.poles.size(); ++j) {
    const cplx w = m.cf.poles[j], c = m.cf.residues[j], g = h / w;
    double* bx = m.b.data();
    double* by = m.b.data() + n;
    const double gr = g.real(), gi = g.imag();
#pragma omp parallel for simd num_threads(th) schedule(static)
    for (std::int64_t i = 0; i < n; ++i) {
      bx[i] = x[i] + gr * f[i];
      by[i] = gi * f[i];
    }
    std::vector<double>& z = m.z[j];
    if (!warm) std::fill(z.begin(), z.end(), 0.0);
    m.solve(h, w, z.data());
    const double* zx = z.data();
    const double* zy = z.data() + n;
    const double cr = 2 * c.real(), ci = 2 * c.imag();
#pragma omp parallel for simd num_threads(th) schedule(static)
    for (std::int64_t i = 0; i < n; ++i) o[i] += cr * zx[i] - ci * zy[i];
  }
}

nlohmann::json RationalExponential::report() const {
  const Impl& m = *p_;
  return {{"linear_solves", m.solves},
          {"krylov_iterations_total", m.total},
          {"krylov_iterations_mean", m.solves > 0 ? double(m.total) / double(m.solves) : 0.0},
          {"krylov_iterations_max", m.max_its},
          {"krylov_max_relative_residual", m.max_res},
          {"rational_degree", m.cf.degree},
          {"rational_max_error", m.cf.max_error}};
}

namespace {

class ExponentialStepper final : public Stepper {
 public:
  ExponentialStepper(DiffusionSystem& system, const IntegratorConfig& cfg)
      : sys_(system), ex_(sys_, cfg.rational_degree, cfg.krylov) {
    x_.resize(sys_.size());
    f0_.resize(sys_.size());
    out_.resize(sys_.size());
  }

  void start(double* u, double t0) override {
    sys_.gather(u, x_.data());
    sys_.expand(x_.data(), t0, u);
  }
  void resume(double*, double) override { last_h_ = -1; }
  engine::StepperCounts counts() const override { return {0, sys_.applies()}; }

  void step(double* u, double& t, double& dt) override {
    const double h = dt;
    sys_.gather(u, x_.data());
    sys_.forcing(t + h, f0_.data());  // F(0): constant in t (checked when the spec is read)
    ex_.jump(x_.data(), f0_.data(), h, out_.data(), last_h_ == h);
    last_h_ = h;
    t = t + h;
    sys_.expand(out_.data(), t, u);
  }

  nlohmann::json report() const override { return ex_.report(); }

 private:
  EcSystem sys_;
  RationalExponential ex_;
  std::vector<double> x_, f0_, out_;
  double last_h_ = -1;
};

}  // namespace

std::unique_ptr<Stepper> make_exponential_stepper(DiffusionSystem& sys, const IntegratorConfig& cfg) {
  return std::make_unique<ExponentialStepper>(sys, cfg);
}

}  // namespace horizon::diffusion
