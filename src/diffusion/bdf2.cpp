// BDF2 (variable step, optionally adaptive with a Milne-device error estimate and an explicit RKL2 start) over the
// linear EC system.
#include "horizon/diffusion/bdf2.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <memory>

#include <fmt/format.h>

#include "horizon/core/errors.hpp"
#include "horizon/diffusion/box_lift.hpp"
#include "horizon/diffusion/rkl2.hpp"

namespace horizon::diffusion {
namespace {

// Adaptive BDF2: GMRES reduces the residual of the predictor x^P by this factor (or reaches solver.tol), so that
// the solver error stays a small fraction of the predictor-corrector difference the step control measures.
constexpr double kPredictorReduction = 0.1;

// Adaptive BDF2: explicit start. While the proposed step needs at most this many RKL2 stages the step is an RKL2
// step (its own error estimate, no linear solve); the first larger step switches to BDF2 for good, with the RKL2
// solutions as its history. Cost model (64^3 cube): a BDF2 step of the smooth phase costs 2 + 2 x 4.6 GMRES
// iterations = 11 FFT pairs, and at equal tolerance BDF2 needs about twice as many steps as RKL2 (larger error
// constant), so RKL2 is cheaper up to about 20 stages per step (measured: switching at 12, 16, 20, 24 stages gave
// 900, 920, 950, 990 FFT pairs at rtol 3e-4 with errors 4.0e-4, 2.1e-4, 1.45e-4, 1.45e-4).
constexpr int kExplicitStartMaxStages = 20;
// With time.lift: box the start runs in float (its transforms see v, not u) on a v that starts smooth, and RKL2 pays
// for longer: 128^3 cube (output.times at the check times, dt 0.5), switching at 20 / 30 stages took 546 / 494 FFT
// pairs at errors 1.9e-4 / 2.3e-4 (rtol 4e-3 / 1.2e-2), 30 stages at rtol 4e-3 585 pairs and 8.6e-5; 12 stages 545
// pairs at 5.4e-4, 40 and 50 stages at rtol 1.2e-2 515 and 564.
constexpr int kLiftedExplicitStartMaxStages = 30;

class Bdf2Stepper final : public Stepper {
 public:
  Bdf2Stepper(DiffusionSystem& system, const IntegratorConfig& cfg)
      : sys_(system), pc_(system), solver_(sys_, pc_, cfg.krylov), cfg_(cfg) {
    const std::size_t n = sys_.size();
    rhs_.resize(n);
    f_.resize(n);
    xc_.resize(n);
    xp_.resize(n);
    h_next_ = cfg.dt_initial > 0 ? cfg.dt_initial : 1e-3 * cfg.dt;
    if (cfg.lift) {  // time.lift: box: the unknowns are v = u - W (EcSystem adds W back), the rest is unchanged
      lift_ = std::make_unique<BoxLift>(system.spec(), system.domain().omega);
      sys_.set_lift(lift_.get());
    }
    if (cfg.adaptive) {
      rk_ = std::make_unique<Rkl2Step>(sys_, cfg.rate, cfg.safety);
      // precision: float: the explicit start in double (float noise, relative to the transformed field's norm
      // |u|, would swamp its third-difference error estimate), except with the lift, whose transforms see a field
      // of v's size (EcSystem::set_lift; 128^3 cube: 57 steps in float as 56 in double).
      precise_start_ = !cfg.lift;
      max_start_stages_ = cfg.lift ? kLiftedExplicitStartMaxStages : kExplicitStartMaxStages;
      rk_->set_precise_stages(precise_start_);
      f0_.resize(n);
      f1_.resize(n);
      explicit_ = true;
    }
  }

  void start(double* u, double t0) override {
    std::vector<double> x(sys_.size());
    sys_.gather(u, x.data());
    sys_.unlift(t0, x.data());
    sys_.expand(x.data(), t0, u);
    resume(u, t0);
  }
  void resume(double*, double) override {  // history and explicit start restart
    hist_.clear();
    hs_.clear();
    f0_valid_ = false;
    explicit_ = rk_ != nullptr;
    stale_ = false;
  }
  bool adaptive() const override { return cfg_.adaptive; }
  void sync(double* u, double t) override {
    if (stale_) sys_.expand(hist_.front().data(), t, u);
    stale_ = false;
  }
  engine::StepperCounts counts() const override { return {rejected_, sys_.applies()}; }

  void step(double* u, double& t, double& dt) override {
    if (hist_.empty()) {
      hist_.emplace_front(sys_.size());
      sys_.gather(u, hist_.front().data());
      sys_.unlift(t, hist_.front().data());  // time.lift: v = u - W(t)
    }
    if (!cfg_.adaptive) {
      take(t, dt, false);
      accept();
      t = t + dt;
      stale_ = true;
      return;
    }
    const double rem = dt;
    double h = std::min(h_next_, cfg_.dt);
    if (rem <= h * (1 + 1e-9)) h = rem;
    else if (rem < 1.5 * h) h = 0.5 * rem;
    while (true) {
      if (explicit_ && rk_->stages(h) > max_start_stages_) explicit_ = false;
      const bool rk = explicit_;
      double err = rk ? take_explicit(t, h) : take(t, h, true);
      const double p = rk || hist_.size() >= 3 ? 3.0 : 2.0;  // error exponent: (order + 1)
      const double fac = !std::isfinite(err) ? 0.25 : err > 0 ? 0.9 * std::pow(err, -1.0 / p) : 2.0;
      if (err <= 1.0) {
        accept();
        if (rk) {
          f0_.swap(f1_);  // F(x^{n+1}) is the next explicit step's first stage
          ++explicit_steps_;
        }
        t += h;
        h_next_ = h * std::min(2.0, std::max(0.2, fac));
        break;
      }
      ++rejected_;
      h *= std::min(0.9, std::max(0.2, fac));
      if (h < 1e-12 * cfg_.dt)
        throw RuntimeError(fmt::format("adaptive BDF2: step size underflow at t = {} (h = {:.3e}, error ratio {:.3e}); "
                                       "loosen time.rtol/atol (atol = 0 fails where u crosses 0)", t, h, err));
    }
    stale_ = true;
    dt = h_next_;
  }

  nlohmann::json report() const override {
    nlohmann::json j = solver_.report();
    if (cfg_.adaptive) j["rkl2_start_steps"] = explicit_steps_;
    return j;
  }

 private:
  // Explicit start: xc_ = one RKL2 step from hist_[0] over [t, t + h]; returns its scaled error estimate.
  double take_explicit(double t, double h) {
    const std::vector<double>& x0 = hist_[0];
    if (!f0_valid_) sys_.rhs(x0.data(), t, f0_.data(), precise_start_);
    f0_valid_ = true;
    const int s = rk_->stages(h);
    const double* y = rk_->take(x0.data(), f0_.data(), t, h, s, xc_.data());  // Y_s written into xc_
    rk_->rhs_of_last(t + h, f1_.data());
    pending_h_ = h;
    return rk_->error_ratio(x0.data(), f0_.data(), y, f1_.data(), h, s, cfg_.rtol, cfg_.atol, cfg_.rms, t);
  }

  // Computes xc_ = x^{n+1} for the step t -> t + h (history in hist_, steps in hs_). Returns the scaled error
  // estimate (adaptive) or 0.
  double take(double t, double h, bool estimate) {
    const std::size_t n = sys_.size();
    const std::vector<double>& x0 = hist_[0];
    const bool bdf2 = hist_.size() >= (cfg_.adaptive ? 3u : 2u);
    double a1 = 1, a2 = 0, b0 = 1;
    if (bdf2) {
      const double w = h / hs_[0];
      a1 = (1 + w) * (1 + w) / (1 + 2 * w);
      a2 = w * w / (1 + 2 * w);
      b0 = (1 + w) / (1 + 2 * w);
    }
    sys_.forcing(t + h, f_.data());
    const double* X0 = x0.data();
    const double* X1 = hist_.size() >= 2 ? hist_[1].data() : nullptr;
    const double* X2 = hist_.size() >= 3 ? hist_[2].data() : nullptr;
    double* R = rhs_.data();
    double* P = xp_.data();
    const double* F = f_.data();
    const double bh = b0 * h;
    if (bdf2) {
#pragma omp parallel for simd num_threads(sys_.threads()) schedule(static)
      for (std::size_t i = 0; i < n; ++i) R[i] = a1 * X0[i] + bh * F[i] - a2 * X1[i];
    } else {
#pragma omp parallel for simd num_threads(sys_.threads()) schedule(static)
      for (std::size_t i = 0; i < n; ++i) R[i] = a1 * X0[i] + bh * F[i];
    }
    // Predictor (initial guess and error estimate).
    double cp = 0.5;  // D_c / (D_c + D_p)
    if (bdf2 && hist_.size() >= 3) {
      // Quadratic extrapolation through (t_n, x0), (t_n - h1, x1), (t_n - h1 - h2, x2) to t_n + h.
      const double h1 = hs_[0], h2 = hs_[1];
      const double s0 = 0, s1 = -h1, s2 = -h1 - h2, s = h;
      const double l0 = (s - s1) * (s - s2) / ((s0 - s1) * (s0 - s2));
      const double l1 = (s - s0) * (s - s2) / ((s1 - s0) * (s1 - s2));
      const double l2 = (s - s0) * (s - s1) / ((s2 - s0) * (s2 - s1));
#pragma omp parallel for simd num_threads(sys_.threads()) schedule(static)
      for (std::size_t i = 0; i < n; ++i) P[i] = l0 * X0[i] + l1 * X1[i] + l2 * X2[i];
      const double dc = b0 * h * h * (h + h1), dp = h * (h + h1) * (h + h1 + h2);
      cp = dc / (dc + dp);
    } else if (hist_.size() == 2) {
      const double w = h / hs_[0];
#pragma omp parallel for simd num_threads(sys_.threads()) schedule(static)
      for (std::size_t i = 0; i < n; ++i) P[i] = X0[i] + w * (X0[i] - X1[i]);
      cp = bdf2 ? 0.0 : h / (2 * h + hs_[0]);  // BE with the linear predictor (fixed-step BDF2: no estimate)
    } else {
      sys_.rhs(X0, t, f_.data());
#pragma omp parallel for simd num_threads(sys_.threads()) schedule(static)
      for (std::size_t i = 0; i < n; ++i) P[i] = X0[i] + h * F[i];
      cp = 0.5;
    }
    std::copy(xp_.begin(), xp_.end(), xc_.begin());
    // Adaptive: GMRES only needs to resolve the corrector relative to the predictor (the error estimate is
    // cp (x^C - x^P)): stop at ||r|| <= max(solver.tol ||b||, kPredictorReduction ||r(x^P)||).
    KrylovResult r = solver_.solve(1.0, b0 * h, rhs_.data(), xc_.data(), !estimate, -1.0,
                                   estimate ? kPredictorReduction : 0.0);
    pending_h_ = h;
    if (!estimate) return 0.0;
    if (!r.converged) return std::numeric_limits<double>::infinity();
    double err = 0, sq = 0;
    const double* C = xc_.data();
    const double atol = cfg_.atol, rtol = cfg_.rtol;
    // time.lift: the tolerance scales with u = v + W.
    const double* W0 = sys_.lift() ? sys_.lift_tables(t).w : nullptr;
    const double* W1 = sys_.lift() ? sys_.lift_tables(t + h).w : nullptr;
    const std::uint32_t* layer = sys_.lift() ? sys_.lift()->layer_of_omega().data() : nullptr;
#pragma omp parallel for num_threads(sys_.threads()) schedule(static) reduction(max : err) reduction(+ : sq)
    for (std::size_t i = 0; i < n; ++i) {
      const double a0 = W0 ? X0[i] + W0[layer[i]] : X0[i], a1 = W1 ? C[i] + W1[layer[i]] : C[i];
      const double sc = atol + rtol * std::max(std::abs(a1), std::abs(a0));
      const double r = std::abs(cp * (C[i] - P[i])) / sc;
      err = std::max(err, r);
      sq += r * r;
    }
    return cfg_.rms ? sys_.rms_over_ranks(sq) : sys_.max_over_ranks(err);
  }

  void accept() {
    if (hist_.size() >= 3) {
      std::vector<double> old = std::move(hist_.back());
      hist_.pop_back();
      old.swap(xc_);
      hist_.push_front(std::move(old));
      xc_.resize(sys_.size());
    } else {
      hist_.push_front(xc_);
    }
    hs_.push_front(pending_h_);
    if (hs_.size() > 2) hs_.pop_back();
    ++accepted_;
  }

  EcSystem sys_;
  PeriodicPreconditioner pc_;
  ShiftedSolver solver_;
  IntegratorConfig cfg_;
  std::deque<std::vector<double>> hist_;  // x^n, x^{n-1}, x^{n-2}
  std::deque<double> hs_;                 // h_{n-1}, h_{n-2} (the steps that produced hist_[0], hist_[1])
  std::vector<double> rhs_, f_, xc_, xp_;
  std::unique_ptr<BoxLift> lift_;  // time.lift: box (the unknowns are v = u - W; sys_ adds W back)
  std::unique_ptr<Rkl2Step> rk_;  // adaptive: explicit start
  std::vector<double> f0_, f1_;   // F(x^n), F(x^{n+1}) of the explicit start
  bool explicit_ = false, f0_valid_ = false, stale_ = false, precise_start_ = true;
  int max_start_stages_ = kExplicitStartMaxStages;
  long long explicit_steps_ = 0;
  double h_next_ = 0, pending_h_ = 0;
  long long accepted_ = 0, rejected_ = 0;
};

}  // namespace

std::unique_ptr<Stepper> make_bdf2_stepper(DiffusionSystem& sys, const IntegratorConfig& cfg) {
  return std::make_unique<Bdf2Stepper>(sys, cfg);
}

}  // namespace horizon::diffusion
