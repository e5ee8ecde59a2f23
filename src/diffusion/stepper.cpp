// Forward Euler and RK4 steppers over any operator (EC or VP), stability limits; the fused FFT steppers live in fft_stepper.cpp.
#include "horizon/diffusion/stepper.hpp"

#include <algorithm>
#include <vector>

#include "horizon/diffusion/fft_stepper.hpp"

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

}  // namespace

std::unique_ptr<Stepper> make_stepper(const Grid& g, Operator& op, const Domain& d, Constraints& c,
                                      const NodeFunction* source, const StepperConfig& cfg) {
  return std::make_unique<GenericStepper>(g, op, d, c, source, cfg);
}

std::unique_ptr<Stepper> make_fused_euler_ec(const Grid& g, const Kernel& k, double nu, const Domain& d,
                                             Constraints& c, const NodeFunction* source, double dt, int threads,
                                             Planner planner) {
  FftStepperConfig cfg;
  cfg.dt = dt;
  cfg.threads = threads;
  cfg.planner = planner;
  return make_fft_linear_stepper(g, k, nu, d, c, source, cfg);
}

}  // namespace horizon::diffusion
