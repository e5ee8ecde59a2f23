// Forward Euler and RK4 steppers with embedded constraints or volume penalization, and the fused linear EC Euler step.
#include "horizon/diffusion/stepper.hpp"

#include <algorithm>
#include <vector>

namespace horizon::diffusion {

double stability_constant(Integrator i) { return i == Integrator::euler ? 2.0 : 2.785; }

double stiffness_rate(const Grid& g, const Kernel& k, double nu, double nonlinear_factor, ConstraintMethod m,
                      double penalty) {
  std::vector<double> sym = kernel_symbol(g, k);
  double mn = *std::min_element(sym.begin(), sym.end());
  double rate = nu * nonlinear_factor * (discrete_beta(g, k) - mn);
  if (m == ConstraintMethod::vp) rate += 1.0 / penalty;
  return rate;
}

namespace {

class GenericStepper final : public Stepper {
 public:
  GenericStepper(const Grid& g, Operator& op, const Domain& d, Constraints& c, const NodeFunction* src,
                 const StepperConfig& cfg)
      : g_(g), op_(op), d_(d), c_(c), src_(src), cfg_(cfg), threads_(resolve_threads(cfg.threads)) {
    const auto n = g.padded_size();
    lu_ = AlignedBuffer(n);
    r_ = AlignedBuffer(n);
    if (cfg.integrator == Integrator::rk4) {
      stage_ = AlignedBuffer(n);
      acc_ = AlignedBuffer(n);
    }
    if (cfg.method == ConstraintMethod::vp) w_ = AlignedBuffer(n);
  }

  void initialize(double* u, double t0) override {
    c_.set_time(t0);
    c_.apply(u);
  }

  void resume(double*) override {}

  void step(double* u, std::int64_t n) override {
    const double dt = cfg_.dt, t = double(n) * dt;
    if (cfg_.integrator == Integrator::euler) {
      rhs(u, t, lu_.data());
      if (cfg_.method == ConstraintMethod::ec) {
        update(u, u, lu_.data(), dt, true);
        c_.set_time(t + dt);
        c_.apply(u);
      } else {
        update(u, u, lu_.data(), dt, false);
      }
      return;
    }
    // Classical RK4: k1..k4 at t, t+dt/2, t+dt/2, t+dt; EC stages constrained at their times.
    double* U = stage_.data();
    double* A = acc_.data();
    double* K = lu_.data();
    const bool ec = cfg_.method == ConstraintMethod::ec;
    const std::int64_t N = g_.padded_size();
    rhs(u, t, K);
    copy(u, U, N);
    axpy_all(A, K, 1.0, true);
    update(U, u, K, 0.5 * dt, ec);
    if (ec) { c_.set_time(t + 0.5 * dt); c_.apply(U); }
    rhs(U, t + 0.5 * dt, K);
    axpy_all(A, K, 2.0, false);
    update(U, u, K, 0.5 * dt, ec);
    if (ec) c_.apply(U);
    rhs(U, t + 0.5 * dt, K);
    axpy_all(A, K, 2.0, false);
    update(U, u, K, dt, ec);
    if (ec) { c_.set_time(t + dt); c_.apply(U); }
    rhs(U, t + dt, K);
    axpy_all(A, K, 1.0, false);
    update(u, u, A, dt / 6.0, ec);
    if (ec) { c_.set_time(t + dt); c_.apply(u); }
  }

 private:
  static void copy(const double* a, double* b, std::int64_t n) { std::copy(a, a + n, b); }

  // F(U, t): EC: chi (L U + r) on Omega (other nodes unused). VP: L U + chi r - (1-chi)/eps (U - w(U)).
  void rhs(const double* U, double t, double* K) {
    op_.apply(U, K, t);
    if (src_) {
      if (src_->depends_on_time() || !r_ready_) {
        src_->evaluate_at(d_.omega, nullptr, t, r_.data());
        r_ready_ = true;
      }
      const double* r = r_.data();
      for_list(d_.omega, [&](std::int64_t m) { K[m] += r[m]; });
    }
    if (cfg_.method == ConstraintMethod::vp) {
      double* w = w_.data();
      copy(U, w, g_.padded_size());
      c_.set_time(t);
      c_.apply(w);
      const double ie = 1.0 / cfg_.penalty;
      auto pen = [&](std::int64_t m) { K[m] -= ie * (U[m] - w[m]); };
      for_list(d_.gamma, pen);
      for_list(d_.gap, pen);
    }
  }

  // out = base + h K on Omega (EC) or all nodes (VP).
  void update(double* out, const double* base, const double* K, double h, bool omega_only) {
    auto f = [&](std::int64_t m) { out[m] = base[m] + h * K[m]; };
    for_list(d_.omega, f);
    if (!omega_only) {
      for_list(d_.gamma, f);
      for_list(d_.gap, f);
    }
  }

  void axpy_all(double* A, const double* K, double s, bool first) {
    auto f = [&](std::int64_t m) { A[m] = first ? s * K[m] : A[m] + s * K[m]; };
    for_list(d_.omega, f);
    if (cfg_.method == ConstraintMethod::vp) {
      for_list(d_.gamma, f);
      for_list(d_.gap, f);
    }
  }

  template <class F>
  void for_list(const std::vector<std::int64_t>& list, F&& f) {
    const std::int64_t n = std::int64_t(list.size());
    const std::int64_t* p = list.data();
#pragma omp parallel for num_threads(threads_) schedule(static)
    for (std::int64_t k = 0; k < n; ++k) f(p[k]);
  }

  const Grid& g_;
  Operator& op_;
  const Domain& d_;
  Constraints& c_;
  const NodeFunction* src_;
  StepperConfig cfg_;
  int threads_;
  AlignedBuffer lu_, r_, stage_, acc_, w_;
  bool r_ready_ = false;
};

class FusedEulerEc final : public Stepper {
 public:
  FusedEulerEc(const Grid& g, const Kernel& k, double nu, const Domain& d, Constraints& c, const NodeFunction* src,
               double dt, int threads, Planner planner)
      : g_(g), d_(d), c_(c), src_(src), dt_(dt), threads_(resolve_threads(threads)), work_(g.padded_size()),
        fft_(g, work_.data(), threads, planner) {  // plans first: FFTW_MEASURE overwrites the buffer
    beta_ = discrete_beta(g, k);
    std::vector<double> mu = sample_kernel(g, k);
    for (std::int64_t n = 0; n < g.padded_size(); ++n) work_[n] = mu[std::size_t(n)];
    fft_.forward();
    sym_.resize(std::size_t(g.spectral_size()));
    const double scale = nu * dt * g.cell_volume() / double(g.nodes());
    for (std::int64_t n = 0; n < g.spectral_size(); ++n) sym_[std::size_t(n)] = fft_.spectrum()[n][0] * scale;
    a_ = 1.0 - nu * dt * beta_;
    if (src_) dtr_ = AlignedBuffer(g.padded_size());
  }

  void initialize(double* u, double t0) override {
    c_.set_time(t0);
    c_.apply(u);
    std::copy(u, u + g_.padded_size(), work_.data());
  }

  void resume(double* u) override { std::copy(u, u + g_.padded_size(), work_.data()); }

  void step(double* u, std::int64_t n) override {
    const double t = double(n) * dt_;
    if (src_ && (src_->depends_on_time() || !r_ready_)) {
      src_->evaluate_at(d_.omega, nullptr, t, dtr_.data());  // r on Omega only (chi removes the rest)
      double* r = dtr_.data();
      const std::int64_t* om = d_.omega.data();
      const std::int64_t no = std::int64_t(d_.omega.size());
      const double dt = dt_;
#pragma omp parallel for num_threads(threads_) schedule(static)
      for (std::int64_t q = 0; q < no; ++q) r[om[q]] *= dt;
      r_ready_ = true;
    }
    fft_.forward();
    fftw_complex* s = fft_.spectrum();
    const double* sym = sym_.data();
    const std::int64_t ns = g_.spectral_size();
#pragma omp parallel for num_threads(threads_) schedule(static)
    for (std::int64_t k = 0; k < ns; ++k) {
      s[k][0] *= sym[k];
      s[k][1] *= sym[k];
    }
    fft_.backward();
    // The fused pass (eq. 45 on Omega, 0 elsewhere; the next FFT input written at the same time).
    double* w = work_.data();
    const double* chi = d_.chi.data();
    const double* r = src_ ? dtr_.data() : nullptr;
    const double a = a_;
    const std::int64_t nx = g_.cells[0], rows = g_.cells[1] * g_.cells[2], px = g_.padded_x();
#pragma omp parallel for num_threads(threads_) schedule(static)
    for (std::int64_t row = 0; row < rows; ++row) {
      const std::int64_t base = row * px;
      if (r) {
        for (std::int64_t i = base; i < base + nx; ++i) {
          const double v = chi[i] * (a * u[i] + w[i] + r[i]);
          u[i] = v;
          w[i] = v;
        }
      } else {
        for (std::int64_t i = base; i < base + nx; ++i) {
          const double v = chi[i] * (a * u[i] + w[i]);
          u[i] = v;
          w[i] = v;
        }
      }
    }
    c_.set_time(t + dt_);
    c_.apply(u, w);
  }

 private:
  const Grid& g_;
  const Domain& d_;
  Constraints& c_;
  const NodeFunction* src_;
  double dt_;
  int threads_;
  AlignedBuffer work_;
  FftPair fft_;
  std::vector<double> sym_;
  double beta_ = 0, a_ = 1;
  AlignedBuffer dtr_;
  bool r_ready_ = false;
};

}  // namespace

std::unique_ptr<Stepper> make_stepper(const Grid& g, Operator& op, const Domain& d, Constraints& c,
                                      const NodeFunction* source, const StepperConfig& cfg) {
  return std::make_unique<GenericStepper>(g, op, d, c, source, cfg);
}

std::unique_ptr<Stepper> make_fused_euler_ec(const Grid& g, const Kernel& k, double nu, const Domain& d,
                                             Constraints& c, const NodeFunction* source, double dt, int threads,
                                             Planner planner) {
  return std::make_unique<FusedEulerEc>(g, k, nu, d, c, source, dt, threads, planner);
}

}  // namespace horizon::diffusion
