// Crank-Nicolson (Rannacher start) and backward Euler for the linear EC system, GMRES with the periodic FFT preconditioner.
#include "horizon/diffusion/implicit.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "horizon/core/errors.hpp"

namespace horizon::diffusion {

ShiftedSolver::ShiftedSolver(EcSystem& sys, PeriodicPreconditioner& pc, const KrylovSettings& s)
    : sys_(sys), pc_(pc), s_(s), gmres_(sys.size(), s, sys.threads(), sys.reduction()) {}

KrylovResult ShiftedSolver::solve(double a, double b, const double* rhs, double* x, bool throw_on_failure, double tol,
                                  double initial_factor) {
  if (a != a_ || b != b_) {
    pc_.set_shift(a, b);
    a_ = a;
    b_ = b;
  }
  auto A = [&](const double* v, double* y) { sys_.shifted_jacobian(a, b, v, y); };
  auto M = [&](const double* v, double* z) { pc_.apply(v, z); };
  const double use_tol = tol > 0 ? tol : s_.tol;
  KrylovResult r = gmres_.solve(A, M, rhs, x, use_tol, initial_factor);
  ++solves_;
  total_ += r.iterations;
  max_ = std::max(max_, r.iterations);
  max_res_ = std::max(max_res_, r.relative_residual);
  if (!r.converged && throw_on_failure)
    throw RuntimeError(fmt::format("GMRES did not converge in {} iterations (relative residual {:.3e} > solver.tol {:.3e}); "
                                   "raise solver.max_iterations or solver.restart, or reduce time.dt",
                                   r.iterations, r.relative_residual, use_tol));
  return r;
}

nlohmann::json ShiftedSolver::report() const {
  return {{"linear_solves", solves_},
          {"krylov_iterations_total", total_},
          {"krylov_iterations_mean", solves_ > 0 ? double(total_) / double(solves_) : 0.0},
          {"krylov_iterations_max", max_},
          {"krylov_max_relative_residual", max_res_}};
}

namespace {

class ThetaStepper final : public Stepper {
 public:
  ThetaStepper(DiffusionSystem& sys, double theta, const IntegratorConfig& cfg)
      : sys_(sys), pc_(sys), solver_(sys_, pc_, cfg.krylov), theta_(theta), cfg_(cfg) {
    const std::size_t n = sys_.size();
    x_.resize(n);
    xp_.resize(n);
    rhs_.resize(n);
    f_.resize(n);
  }

  void start(double* u, double t0) override {
    sys_.gather(u, x_.data());
    sys_.expand(x_.data(), t0, u);
  }
  void resume(double*, double) override { started_ = false; }
  engine::StepperCounts counts() const override { return {0, sys_.applies()}; }

  void step(double* u, double& t, double& dt) override {
    sys_.gather(u, x_.data());
    if (!started_ && theta_ < 1.0) {  // Rannacher start: two backward Euler half steps
      advance(1.0, t, 0.5 * dt, x_.data());
      advance(1.0, t + 0.5 * dt, 0.5 * dt, x_.data());
    } else {
      advance(theta_, t, dt, x_.data());
    }
    started_ = true;
    sys_.expand(x_.data(), t + dt, u);
    t = t + dt;
  }

  nlohmann::json report() const override { return solver_.report(); }

 private:
  // x <- x^{n+1} of the theta-method from x = x^n at time t.
  void advance(double theta, double t, double h, double* x) {
    const std::size_t n = sys_.size();
    if (theta < 1.0) {
      sys_.rhs(x, t, f_.data());
      for (std::size_t i = 0; i < n; ++i) rhs_[i] = x[i] + (1.0 - theta) * h * f_[i];
    } else {
      std::copy(x, x + n, rhs_.data());
    }
    sys_.forcing(t + h, f_.data());
    for (std::size_t i = 0; i < n; ++i) rhs_[i] += theta * h * f_[i];
    // Initial guess: linear extrapolation of the last two solutions (x itself at the start).
    std::vector<double>& g = xp_;
    if (have_prev_ && prev_h_ == h)
      for (std::size_t i = 0; i < n; ++i) g[i] = 2.0 * x[i] - prev_[i];
    else
      std::copy(x, x + n, g.data());
    prev_.assign(x, x + n);
    solver_.solve(1.0, theta * h, rhs_.data(), g.data());
    std::copy(g.begin(), g.end(), x);
    have_prev_ = true;
    prev_h_ = h;
  }

  EcSystem sys_;
  PeriodicPreconditioner pc_;
  ShiftedSolver solver_;
  double theta_;
  IntegratorConfig cfg_;
  std::vector<double> x_, xp_, rhs_, f_, prev_;
  bool started_ = false, have_prev_ = false;
  double prev_h_ = 0;
};

}  // namespace

std::unique_ptr<Stepper> make_crank_nicolson_stepper(DiffusionSystem& sys, const IntegratorConfig& cfg) {
  return std::make_unique<ThetaStepper>(sys, 0.5, cfg);
}

std::unique_ptr<Stepper> make_backward_euler_stepper(DiffusionSystem& sys, const IntegratorConfig& cfg) {
  return std::make_unique<ThetaStepper>(sys, 1.0, cfg);
}

}  // namespace horizon::diffusion
