// RKL2 super-time-stepping (Meyer, Balsara & Aslam, J. Comput. Phys. 257 (2014)) with constraints at every stage.
#include "horizon/diffusion/rkl2.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <fmt/format.h>

#include "horizon/core/errors.hpp"
#include "horizon/diffusion/box_lift.hpp"

namespace horizon::diffusion {

int rkl2_stages(double rate, double dt, double safety) {
  const double X = rate * dt / safety;
  const double s = std::ceil((-1.0 + std::sqrt(9.0 + 8.0 * X)) / 2.0 - 1e-12);
  if (!(s <= double(kMaxRkl2Stages)))
    throw RuntimeError(fmt::format("RKL2 would need {:.3g} stages per step at dt = {:.3g} (more than {})", s, dt,
                                   kMaxRkl2Stages));
  return std::max(int(s), 2);
}

Rkl2Step::Rkl2Step(EcSystem& sys, double rate, double safety) : sys_(sys), rate_(rate), safety_(safety) {
  for (auto* v : {&a_, &b_}) v->resize(sys.size());
}

const Rkl2Step::Coefficients& Rkl2Step::coefficients(int s) {
  auto it = cache_.find(s);
  if (it != cache_.end()) return it->second;
  Coefficients c;
  std::vector<double> b(std::size_t(s + 1));
  for (int j = 0; j <= s; ++j) b[std::size_t(j)] = j <= 2 ? 1.0 / 3.0 : (double(j) * j + j - 2.0) / (2.0 * j * (j + 1.0));
  const double w1 = 4.0 / (double(s) * s + s - 2.0);
  c.mu.assign(std::size_t(s + 1), 0.0);
  c.nu = c.mu;
  c.mt = c.mu;
  c.gt = c.mu;
  c.ct = c.mu;
  c.mt[1] = b[1] * w1;
  c.ct[0] = 0.0;
  c.ct[1] = c.mt[1];
  for (int j = 2; j <= s; ++j) {
    const std::size_t J = std::size_t(j);
    c.mu[J] = (2.0 * j - 1.0) / j * b[J] / b[J - 1];
    c.nu[J] = -(j - 1.0) / j * b[J] / b[J - 2];
    c.mt[J] = c.mu[J] * w1;
    c.gt[J] = -(1.0 - b[J - 1]) * c.mt[J];
    // Stage times from the same recurrence applied to u' = 1 (exact for the time variable).
    c.ct[J] = c.mu[J] * c.ct[J - 1] + c.nu[J] * c.ct[J - 2] + c.mt[J] + c.gt[J];
  }
  return cache_.emplace(s, std::move(c)).first->second;
}

namespace {

struct StageCoefficients {
  double mu, nu, c0, mtd, gtd;
};

// One RKL2 stage over Omega: Y_j = mu Y_{j-1} + nu Y_{j-2} + c0 Y_0 + mt h F(Y_{j-1}) + gt h F(Y_0), written to yj
// and to the field U (T: double, or float for EcSystem::field_f()); F(Y_{j-1}) = LU (+ r) on the padded layout.
// InPlace: Y_{j-2} is yj itself (read first).
template <bool InPlace, bool Source, class T>
void stage_pass(std::int64_t N, int th, const std::int64_t* om, T* U, const T* LU, const double* r,
                const double* ym1, const double* ym2, double* yj, const double* y0, const double* f0,
                const StageCoefficients& k) {
  const double mu = k.mu, nv = k.nu, c0 = k.c0, mtd = k.mtd, gtd = k.gtd;
#pragma omp parallel for num_threads(th) schedule(static)
  for (std::int64_t i = 0; i < N; ++i) {
    const std::int64_t p = om[i];
    const double y2 = InPlace ? yj[i] : ym2[i];
    const double F = Source ? double(LU[p]) + r[p] : double(LU[p]);
    const double v = mu * ym1[i] + nv * y2 + c0 * y0[i] + mtd * F + gtd * f0[i];
    yj[i] = v;
    U[p] = T(v);
  }
}

// One stage of the increment form (float field of a linear EC system, EcSystem::increments()): d_j = Y_j - Y_0,
// d_j = mu d_{j-1} + nu d_{j-2} + mt h L_{j-1} + (mt + gt) h F(Y_0) (the Y_0 terms cancel: mu + nu + c0 = 1), where
// F(Y_{j-1}) = F(Y_0) + L_{j-1} and L_{j-1} = LU the transform of the increment d_{j-1}; written to dj and to U.
// First: d_{j-2} = d_0 = 0 (no dm2). dj may be dm2 (read first at the same index).
template <bool First>
void increment_pass(std::int64_t N, int th, const std::int64_t* om, float* U, const float* LU, const float* dm1,
                    const float* dm2, float* dj, const double* f0, double mu, double nv, double mtd, double ftd) {
#pragma omp parallel for num_threads(th) schedule(static)
  for (std::int64_t i = 0; i < N; ++i) {
    const std::int64_t p = om[i];
    const double d2 = First ? 0.0 : double(dm2[i]);
    const float v = float(mu * double(dm1[i]) + nv * d2 + mtd * double(LU[p]) + ftd * f0[i]);
    dj[i] = v;
    U[p] = v;
  }
}

// stage_pass with its compile-time flag chosen at run time.
template <bool InPlace, class T>
void stage_pass_for(bool source, std::int64_t N, int th, const std::int64_t* om, T* U, const T* LU,
                    const double* r, const double* ym1, const double* ym2, double* yj, const double* y0,
                    const double* f0, const StageCoefficients& k) {
  if (source) stage_pass<InPlace, true>(N, th, om, U, LU, r, ym1, ym2, yj, y0, f0, k);
  else stage_pass<InPlace, false>(N, th, om, U, LU, r, ym1, ym2, yj, y0, f0, k);
}

}  // namespace

template <>
const double* Rkl2Step::applied<double>() const {
  return sys_.applied();
}
template <>
const float* Rkl2Step::applied<float>() const {
  return sys_.applied_f();
}

bool Rkl2Step::float_field() const { return sys_.single() && !precise_stages_; }

bool Rkl2Step::increment_form() const { return increments_ && float_field() && sys_.increments(); }

const double* Rkl2Step::take(const double* y0, const double* f0, double t, double h, int s, double* out) {
  if (increment_form()) return take_increments(y0, f0, t, h, s, out);
  return float_field() ? take_on(sys_.field_f(), y0, f0, t, h, s, out) : take_on(sys_.field(), y0, f0, t, h, s, out);
}

const double* Rkl2Step::take_increments(const double* y0, const double* f0, double t, double h, int s, double* out) {
  const Coefficients& C = coefficients(s);
  const std::int64_t N = std::int64_t(sys_.size());
  const int th = sys_.threads();
  const std::int64_t* om = sys_.domain().omega.data();
  float* U = sys_.field_f();
  if (da_.size() != std::size_t(N)) {
    da_.resize(std::size_t(N));
    db_.resize(std::size_t(N));
  }
  inc_t0_ = t;
  inc_f0_ = f0;
  float* m1 = db_.data();  // d_{j-1}
  float* m2 = nullptr;     // d_{j-2} (null while it is d_0 = 0)
  {
    const double m1h = C.mt[1] * h;
#pragma omp parallel for num_threads(th) schedule(static)
    for (std::int64_t i = 0; i < N; ++i) {
      const float v = float(m1h * f0[i]);
      m1[i] = v;
      U[om[i]] = v;
    }
  }
  for (int j = 2; j <= s; ++j) {
    sys_.apply_increment(t + C.ct[std::size_t(j - 1)] * h, t);  // L_{j-1} = F(Y_{j-1}) - F(Y_0) at Y_{j-1}'s time
    const float* LU = sys_.applied_f();
    const double mu = C.mu[std::size_t(j)], nv = C.nu[std::size_t(j)];
    const double mtd = C.mt[std::size_t(j)] * h, ftd = (C.mt[std::size_t(j)] + C.gt[std::size_t(j)]) * h;
    if (m2) {
      increment_pass<false>(N, th, om, U, LU, m1, m2, m2, f0, mu, nv, mtd, ftd);
      std::swap(m1, m2);
    } else {
      increment_pass<true>(N, th, om, U, LU, m1, nullptr, da_.data(), f0, mu, nv, mtd, ftd);
      m2 = m1;
      m1 = da_.data();
    }
  }
  double* y = out ? out : a_.data();
#pragma omp parallel for num_threads(th) schedule(static)
  for (std::int64_t i = 0; i < N; ++i) y[i] = y0[i] + double(m1[i]);
  return y;
}

template <class T>
const double* Rkl2Step::take_on(T* U, const double* y0, const double* f0, double t, double h, int s, double* out) {
  const Coefficients& C = coefficients(s);
  const std::int64_t N = std::int64_t(sys_.size());
  const int th = sys_.threads();
  const std::int64_t* om = sys_.domain().omega.data();
  // Y1 = Y0 + mu~_1 h F(Y0) into b; then Y_j overwrites Y_{j-2} (read first at the same index), so two buffers
  // rotate: m1 = Y_{j-1}, m2 = Y_{j-2} (null while Y_{j-2} is the caller's y0, when Y_2 goes to a).
  double* m1 = b_.data();
  double* m2 = nullptr;
  // Stage j's time (Y_j is evaluated there); the last one is t + h exactly (rhs_of_last).
  auto stage_time = [&](int j) { return j == s ? t + h : t + C.ct[std::size_t(j)] * h; };
  // With a lift (time.lift: box) the unknowns are v and the field takes v too (EcSystem::set_lift).
  {
    const double m1h = C.mt[1] * h;
#pragma omp parallel for num_threads(th) schedule(static)
    for (std::int64_t i = 0; i < N; ++i) {
      const double v = y0[i] + m1h * f0[i];
      m1[i] = v;
      U[om[i]] = T(v);
    }
  }
  for (int j = 2; j <= s; ++j) {
    const double tp = stage_time(j - 1);
    sys_.apply_field(tp, precise_stages_);  // F(Y_{j-1}) at its stage time
    const T* LU = applied<T>();
    const double* r = sys_.source();
    const double mu = C.mu[std::size_t(j)], nv = C.nu[std::size_t(j)], c0 = 1.0 - mu - nv;
    const double mtd = C.mt[std::size_t(j)] * h, gtd = C.gt[std::size_t(j)] * h;
    double* yj = j == s && out ? out : m2 ? m2 : a_.data();
    const StageCoefficients k{mu, nv, c0, mtd, gtd};
    if (m2 && yj == m2) stage_pass_for<true>(r, N, th, om, U, LU, r, m1, nullptr, yj, y0, f0, k);
    else stage_pass_for<false>(r, N, th, om, U, LU, r, m1, m2 ? m2 : y0, yj, y0, f0, k);
    m2 = m1;
    m1 = yj;
  }
  return m1;
}

void Rkl2Step::rhs_of_last(double t, double* f) {
  if (increment_form()) {  // F(Y_s) = F(Y_0) + L (E_0 d_s + D(t) - D(t_0)); the field holds d_s
    sys_.apply_increment(t, inc_t0_);
    const float* LU = sys_.applied_f();
    const double* f0 = inc_f0_;
    const std::int64_t N = std::int64_t(sys_.size());
    const std::int64_t* om = sys_.domain().omega.data();
#pragma omp parallel for num_threads(sys_.threads()) schedule(static)
    for (std::int64_t i = 0; i < N; ++i) f[i] = f0[i] + double(LU[om[i]]);
    return;
  }
  sys_.apply_field(t, precise_stages_);
  if (float_field()) last_rhs(sys_.applied_f(), f);
  else last_rhs(sys_.applied(), f);
}

template <class T>
void Rkl2Step::last_rhs(const T* LU, double* f) const {
  const double* r = sys_.source();
  const std::int64_t N = std::int64_t(sys_.size());
  const std::int64_t* om = sys_.domain().omega.data();
#pragma omp parallel for num_threads(sys_.threads()) schedule(static)
  for (std::int64_t i = 0; i < N; ++i) f[i] = double(LU[om[i]]) + (r ? r[om[i]] : 0.0);
}

double rkl2_error_constant(int s) {
  // R_s(z) = a_s + b_s P_s(1 + w1 z) (Legendre P_s): its z^3 coefficient is b_s w1^3 P_s'''(1) / 6 with
  // P_s'''(1) = (s+3)! / (48 (s-3)!), so the local error on u' = lambda u is (1/6 - that) (h lambda)^3 u.
  const double S = s, b = (S * S + S - 2.0) / (2.0 * S * (S + 1.0)), w1 = 4.0 / (S * S + S - 2.0);
  const double p3 = s < 3 ? 0.0 : (S + 3) * (S + 2) * (S + 1) * S * (S - 1) * (S - 2) / 48.0;
  return std::abs(1.0 / 6.0 - b * w1 * w1 * w1 * p3 / 6.0);
}

double Rkl2Step::error_ratio(const double* y0, const double* f0, const double* y, const double* f1, double h, int s,
                             double rtol, double atol, bool rms, double t) const {
  const std::int64_t N = std::int64_t(sys_.size());
  // [12 (y0 - y) + 6 h (f0 + f1)] = h^3 u_ttt + O(h^4); times the stage count's error constant.
  const double k = rkl2_error_constant(s);
  const double c12 = 12.0 * k, c6 = 6.0 * h * k;
  // time.lift: the tolerance scales with u = v + W (W at t and t + h on the node's layer).
  const double *W0 = nullptr, *W1 = nullptr;
  const std::uint32_t* layer = nullptr;
  if (sys_.lift() && !std::isnan(t)) {
    W0 = sys_.lift_tables(t).w;
    W1 = sys_.lift_tables(t + h).w;
    layer = sys_.lift()->layer_of_omega().data();
  }
  double err = 0, sq = 0;
#pragma omp parallel for num_threads(sys_.threads()) schedule(static) reduction(max : err) reduction(+ : sq)
  for (std::int64_t i = 0; i < N; ++i) {
    const double est = c12 * (y0[i] - y[i]) + c6 * (f0[i] + f1[i]);
    const double a0 = W0 ? y0[i] + W0[layer[i]] : y0[i], a1 = W1 ? y[i] + W1[layer[i]] : y[i];
    const double sc = atol + rtol * std::max(std::abs(a0), std::abs(a1));
    const double r = std::abs(est) / sc;
    err = std::max(err, r);
    sq += r * r;
  }
  return rms ? sys_.rms_over_ranks(sq) : sys_.max_over_ranks(err);
}

namespace {

class Rkl2Stepper final : public Stepper {
 public:
  Rkl2Stepper(DiffusionSystem& sys, const IntegratorConfig& cfg) : sys_(sys), cfg_(cfg), rk_(sys_, cfg.rate, cfg.safety) {
    s_ = std::max(rk_.stages(cfg.dt), cfg.stages);
    y0_.resize(sys_.size());
    y1_.resize(sys_.size());
    f0_.resize(sys_.size());
    if (cfg.adaptive) f1_.resize(sys_.size());
    h_next_ = cfg.dt_initial > 0 ? cfg.dt_initial : std::min(cfg.dt, 1.0 / std::max(cfg.rate, 1e-300));
  }

  void start(double* u, double t0) override {
    sys_.gather(u, y0_.data());
    sys_.expand(y0_.data(), t0, u);
    f0_valid_ = false;
    stale_ = false;
  }
  void resume(double* u, double) override {
    sys_.gather(u, y0_.data());
    f0_valid_ = false;
    stale_ = false;
  }
  bool adaptive() const override { return cfg_.adaptive; }
  void sync(double* u, double t) override {
    if (stale_) sys_.expand(y0_.data(), t, u);
    stale_ = false;
  }
  engine::StepperCounts counts() const override { return {rejected_, sys_.applies()}; }

  void step(double*, double& t, double& dt) override {
    if (!cfg_.adaptive) {
      const int s = dt == cfg_.dt ? s_ : std::max(rk_.stages(dt), 2);
      sys_.rhs(y0_.data(), t, f0_.data());
      rk_.take(y0_.data(), f0_.data(), t, dt, s, y1_.data());  // c_s = 1
      y0_.swap(y1_);
      stale_ = true;
      t = t + dt;
      return;
    }
    // Adaptive: F(y^{n+1}) of an accepted step is the next step's first stage (FSAL).
    if (!f0_valid_) sys_.rhs(y0_.data(), t, f0_.data(), true);
    f0_valid_ = true;
    const double rem = dt;
    double h = std::min(h_next_, cfg_.dt);
    if (rem <= h * (1 + 1e-9)) h = rem;
    else if (rem < 1.5 * h) h = 0.5 * rem;
    while (true) {
      const int s = rk_.stages(h);
      const double* y = rk_.take(y0_.data(), f0_.data(), t, h, s, y1_.data());
      rk_.rhs_of_last(t + h, f1_.data());
      const double err = rk_.error_ratio(y0_.data(), f0_.data(), y, f1_.data(), h, s, cfg_.rtol, cfg_.atol, cfg_.rms);
      const double fac = !std::isfinite(err) ? 0.1 : err > 0 ? 0.8 * std::pow(err, -1.0 / 3.0) : 2.0;
      if (err <= 1.0) {
        y0_.swap(y1_);
        f0_.swap(f1_);
        t += h;
        stage_sum_ += s;
        ++accepted_;
        s_max_ = std::max(s_max_, s);
        h_next_ = h * std::min(2.0, std::max(0.2, fac));
        break;
      }
      ++rejected_;
      h *= std::min(0.9, std::max(0.1, fac));
      if (h < 1e-12 * cfg_.dt)
        throw RuntimeError(fmt::format("adaptive RKL2: step size underflow at t = {} (h = {:.3e}, error ratio {:.3e}); "
                                       "loosen time.rtol/atol (atol = 0 fails where u crosses 0)", t, h, err));
    }
    stale_ = true;
    dt = h_next_;
  }

  nlohmann::json report() const override {
    nlohmann::json j{{"rkl2_stages", cfg_.adaptive ? s_max_ : s_}};
    if (cfg_.adaptive) j["rkl2_stages_mean"] = accepted_ > 0 ? double(stage_sum_) / double(accepted_) : 0.0;
    return j;
  }

 private:
  EcSystem sys_;
  IntegratorConfig cfg_;
  Rkl2Step rk_;
  int s_ = 2;
  std::vector<double> y0_, y1_, f0_, f1_;  // y1_: the step's result, swapped into y0_ when accepted
  bool f0_valid_ = false;  // adaptive: f0_ = F(y0_) at the start of the next step
  bool stale_ = false;     // u is behind y0_ until sync
  double h_next_ = 0;
  long long accepted_ = 0, rejected_ = 0, stage_sum_ = 0;
  int s_max_ = 0;
};

}  // namespace

std::unique_ptr<Stepper> make_rkl2_stepper(DiffusionSystem& sys, const IntegratorConfig& cfg) {
  return std::make_unique<Rkl2Stepper>(sys, cfg);
}

}  // namespace horizon::diffusion
