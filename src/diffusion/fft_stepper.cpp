// Fused linear FFT steppers (Euler EC/VP, RK4 EC/VP) in double or float: FFTs in place on the state, one spectral pass, O(|Gamma|) constraints.
#include "horizon/diffusion/fft_stepper.hpp"

#include <algorithm>
#include <stdexcept>
#include <type_traits>
#include <vector>

namespace horizon::diffusion {
namespace {

// Maximal runs [b, e) of equal node kind in storage order, per kind (absolute padded indices).
struct Spans {
  std::vector<std::int64_t> omega, gap;  // flattened pairs b0, e0, b1, e1, ...
  std::vector<std::int64_t> rows;        // every row's real nodes
};

Spans build_spans(const Grid& g, const Domain& d) {
  Spans s;
  const std::int64_t nx = g.cells[0], rows = g.cells[1] * g.cells[2], px = g.padded_x();
  for (std::int64_t r = 0; r < rows; ++r) {
    s.rows.push_back(r * px);
    s.rows.push_back(r * px + nx);
    std::int64_t i = 0;
    while (i < nx) {
      const std::int64_t b = r * px + i;
      const NodeKind k = d.kind[std::size_t(b)];
      std::int64_t e = b;
      while (e < r * px + nx && d.kind[std::size_t(e)] == k) ++e;
      if (k == NodeKind::omega) { s.omega.push_back(b); s.omega.push_back(e); }
      if (k == NodeKind::gap) { s.gap.push_back(b); s.gap.push_back(e); }
      i = e - r * px;
    }
  }
  return s;
}

// f(b, e) for each span, in parallel.
template <class F>
void for_spans(const std::vector<std::int64_t>& sp, int threads, F&& f) {
  const std::int64_t n = std::int64_t(sp.size() / 2);
  const std::int64_t* p = sp.data();
#pragma omp parallel for num_threads(threads) schedule(static)
  for (std::int64_t q = 0; q < n; ++q) f(p[2 * q], p[2 * q + 1]);
}

template <class T>
class FftLinearStepper final : public Stepper {
  static constexpr bool kFloat = std::is_same_v<T, float>;

 public:
  FftLinearStepper(const Grid& g, const Kernel& k, double nu, const Domain& d, Constraints& c, const NodeFunction* src,
                   const FftStepperConfig& cfg)
      : g_(g), d_(d), c_(c), src_(src), cfg_(cfg), th_(resolve_threads(cfg.threads)), spans_(build_spans(g, d)) {
    const std::int64_t np = g.padded_size();
    // Plans on a scratch buffer (MEASURE overwrites it); the double Euler step then runs them on the caller's u.
    const bool euler = cfg.integrator == Integrator::euler;
    const bool own_buffer = kFloat || !euler;
    work_ = BasicAlignedBuffer<T>(np);
    fft_ = std::make_unique<BasicFftPair<T>>(g, work_.data(), cfg.threads, cfg.planner);
    // The real, pre-scaled kernel spectrum (see the header); double: computed in the plan buffer.
    const double beta = discrete_beta(g, k);
    const double inv_n = 1.0 / double(g.nodes()), dt = cfg.dt;
    auto scale = [&](double s) {  // s = dV mu_hat_k
      return T(euler ? (1.0 - nu * dt * beta + nu * dt * s) * inv_n : nu * (s - beta) * inv_n);
    };
    mult_.resize(std::size_t(g.spectral_size()));
    if constexpr (kFloat) {
      std::vector<double> sym = kernel_symbol(g, k);
      for (std::size_t q = 0; q < sym.size(); ++q) mult_[q] = scale(sym[q]);
    } else {
      kernel_symbol_into(g, k, work_.data(), *fft_);
      for (std::size_t q = 0; q < mult_.size(); ++q) mult_[q] = scale(work_[std::int64_t(q)]);
    }
    if (!own_buffer) work_.release();  // the double Euler step transforms the caller's u in place
    if (src_) r_ = AlignedBuffer(np);
    if (!euler) acc_ = BasicAlignedBuffer<T>(np);
    if (kFloat && !euler) base_ = BasicAlignedBuffer<T>(np);
    if (cfg.method == ConstraintMethod::vp) {
      old_g_.resize(d.gamma.size());
      w_g_.resize(d.gamma.size());
      old_l_.resize(d.gap.size());
    }
  }

  void initialize(double* u, double t0) override {
    c_.set_time(t0);
    c_.apply(u);
    resume(u);
  }

  // Float EC keeps the state in work_ between steps (u is written by sync() only): no double pass per step.
  bool owns_state() const override { return kFloat && cfg_.method == ConstraintMethod::ec; }

  void sync(double* u) override {
    if (!owns_state()) return;
    const T* b = work_.data();
    const std::int64_t nx = g_.cells[0], px = g_.padded_x(), rows = g_.cells[1] * g_.cells[2];
#pragma omp parallel for num_threads(th_) schedule(static)
    for (std::int64_t row = 0; row < rows; ++row) {
      for (std::int64_t i = row * px; i < row * px + nx; ++i) u[i] = double(b[i]);
      for (std::int64_t i = row * px + nx; i < (row + 1) * px; ++i) u[i] = 0.0;
    }
  }

  std::vector<double> gather(const double* u, const std::vector<std::int64_t>& nodes) override {
    if (!owns_state()) return Stepper::gather(u, nodes);
    std::vector<double> v;
    v.reserve(nodes.size());
    for (std::int64_t n : nodes) v.push_back(double(work_[n]));
    return v;
  }

  void resume(double* u) override {
    const std::int64_t np = g_.padded_size();
    if (work_.size()) std::copy(u, u + np, work_.data());
    if (base_.size()) std::copy(u, u + np, base_.data());
  }

  void step(double* u, std::int64_t n) override {
    if (cfg_.integrator == Integrator::euler) {
      if constexpr (!kFloat) {
        if (!fft_->compatible(u)) throw std::runtime_error("fused FFT step: the state array is not fftw_malloc-aligned");
      }
      euler(u, n);
    } else {
      rk4(u, n);
    }
  }

 private:
  // r (source) at time t into r_ (Omega entries), when it changed.
  void source_at(double t) {
    if (!src_ || (r_ready_ && (!src_->depends_on_time() || t == r_time_))) return;
    src_->evaluate_at(d_.omega, nullptr, t, r_.data());
    r_ready_ = true;
    r_time_ = t;
  }

  // b <- c2r(mult * r2c(b)), in place.
  void convolve(T* b) {
    fft_->forward(b);
    const std::int64_t ns = g_.spectral_size();
    const T* m = mult_.data();
#pragma omp parallel for num_threads(th_) schedule(static)
    for (std::int64_t q = 0; q < ns; ++q) {
      b[2 * q] *= m[q];
      b[2 * q + 1] *= m[q];
    }
    fft_->backward(b);
  }

  // VP: the pre-step Gamma/Lambda values of U (double array) and w_Gamma(U) at time t; U is left unchanged.
  void vp_gather(double* U, double t) {
    const auto& gm = d_.gamma;
    const auto& gp = d_.gap;
    for (std::size_t q = 0; q < gm.size(); ++q) old_g_[q] = U[gm[q]];
    for (std::size_t q = 0; q < gp.size(); ++q) old_l_[q] = U[gp[q]];
    c_.set_time(t);
    c_.apply(U);
    for (std::size_t q = 0; q < gm.size(); ++q) {
      w_g_[q] = U[gm[q]];
      U[gm[q]] = old_g_[q];
    }
    for (std::size_t q = 0; q < gp.size(); ++q) U[gp[q]] = old_l_[q];
  }

  // Forward Euler. EC: u^{n+1} = chi (u + dt (L u + r)) + Gamma values from the new interior at t + dt.
  // VP: u^{n+1} = u + dt (L u + chi r - (1 - chi)/eps (u - w(u))).
  void euler(double* u, std::int64_t n) {
    const double dt = cfg_.dt, t = double(n) * dt;
    const bool vp = cfg_.method == ConstraintMethod::vp;
    source_at(t);
    if (vp) vp_gather(u, t);
    T* b;
    if constexpr (kFloat) b = work_.data();
    else b = u;
    convolve(b);  // b = u + dt L u on every node
    const double* r = src_ ? r_.data() : nullptr;
    const std::int64_t nx = g_.cells[0], px = g_.padded_x(), rows = g_.cells[1] * g_.cells[2];
    // The one real pass: only with a source, or for float VP, which writes the double state every step (float EC
    // keeps its state in b, written to u by sync()).
    if (r || (kFloat && vp)) {
      for_spans(spans_.omega, th_, [&](std::int64_t lo, std::int64_t hi) {
        if (r)
          for (std::int64_t i = lo; i < hi; ++i) b[i] += T(dt * r[i]);
        if constexpr (kFloat)
          if (vp)
            for (std::int64_t i = lo; i < hi; ++i) u[i] = double(b[i]);
      });
    }
    if (vp) {
      if constexpr (kFloat) {  // Gamma and Lambda evolve too: write the double state there as well
        for_spans(spans_.gap, th_, [&](std::int64_t lo, std::int64_t hi) {
          for (std::int64_t i = lo; i < hi; ++i) u[i] = double(b[i]);
        });
      }
      const double ie = dt / cfg_.penalty;
      const auto& gm = d_.gamma;
      const auto& gp = d_.gap;
      for (std::size_t q = 0; q < gm.size(); ++q) {
        b[gm[q]] -= T(ie * (old_g_[q] - w_g_[q]));
        if constexpr (kFloat) u[gm[q]] = double(b[gm[q]]);
      }
      for (std::size_t q = 0; q < gp.size(); ++q) {
        b[gp[q]] -= T(ie * old_l_[q]);
        if constexpr (kFloat) u[gp[q]] = double(b[gp[q]]);
      }
    } else {
      c_.set_time(t + dt);
      if constexpr (kFloat) c_.apply(b);  // Gamma from the new interior; Lambda = 0 (float: on the state b)
      else c_.apply(u);                   // (double: u IS b)
    }
    if constexpr (!kFloat) {  // c2r left the padding undefined: keep the state clean
#pragma omp parallel for num_threads(th_) schedule(static)
      for (std::int64_t row = 0; row < rows; ++row)
        for (std::int64_t i = row * px + nx; i < (row + 1) * px; ++i) u[i] = 0.0;
    }
  }

  // Classical RK4, stages at t, t + dt/2, t + dt/2, t + dt. One fused pass per stage over Omega (EC) or all
  // nodes (VP): k = L U + r; acc += c k; next stage U = u + h k (last stage: u += dt/6 (acc + k)).
  // b (= work_) holds the stage vector and is transformed in place. EC: constraints at each stage time.
  // Float (EC only): the base u^n is kept in float (base_), the constraints act on the float stage b, and u is
  // left to sync().
  void rk4(double* u, std::int64_t n) {
    const double dt = cfg_.dt, t = double(n) * dt;
    const bool vp = cfg_.method == ConstraintMethod::vp;
    T* b = work_.data();
    T* A = acc_.data();
    const double ts[4] = {t, t + 0.5 * dt, t + 0.5 * dt, t + dt};
    const double hs[4] = {0.5 * dt, 0.5 * dt, dt, dt / 6.0};
    const double cs[4] = {1.0, 2.0, 2.0, 1.0};
    for (int s = 0; s < 4; ++s) {
      source_at(ts[s]);
      if (vp) vp_gather_stage(b, u, ts[s]);
      convolve(b);  // b = L U_s
      const double* r = src_ ? r_.data() : nullptr;
      const T h = T(hs[s]), c = T(cs[s]);
      auto pass = [&](std::int64_t lo, std::int64_t hi, bool with_r) {
        const T* base;
        if constexpr (kFloat) base = base_.data();
        else base = u;
        for (std::int64_t i = lo; i < hi; ++i) {
          const T k = b[i] + (with_r ? T(r[i]) : T(0));
          if (s == 0) {
            A[i] = k;
            b[i] = T(base[i]) + h * k;
          } else if (s < 3) {
            A[i] += c * k;
            b[i] = T(base[i]) + h * k;
          } else {
            b[i] = T(base[i]) + h * (A[i] + k);
          }
        }
        if constexpr (kFloat) {
          if (s == 3) std::copy(b + lo, b + hi, base_.data() + lo);
        } else {
          if (s == 3) std::copy(b + lo, b + hi, u + lo);
        }
      };
      if (vp) {
        // Every node evolves; r_ is zero off Omega. Then the penalty corrections on Gamma and Lambda.
        for_spans(spans_.rows, th_, [&](std::int64_t lo, std::int64_t hi) { pass(lo, hi, r != nullptr); });
        vp_penalty_stage(b, A, u, s, hs[s], cs[s]);
        continue;
      }
      for_spans(spans_.omega, th_, [&](std::int64_t lo, std::int64_t hi) { pass(lo, hi, r != nullptr); });
      c_.set_time(s < 3 ? ts[s + 1] : t + dt);
      if constexpr (kFloat) {
        c_.apply(b);  // b holds the stage's (or, last, the new) Omega values; the float state stays in b
      } else {
        c_.apply(b, s == 3 ? u : nullptr);
      }
    }
  }

  // VP RK4 is fused in double only (has_fused_fft_stepper): these are its helpers.
  void vp_gather_stage(T* b, double* u, double ts) {
    if constexpr (kFloat) {
      (void)b; (void)u; (void)ts;
      throw std::logic_error("VP RK4 is not fused in float");
    } else {
      (void)u;
      vp_gather(b, ts);
    }
  }
  void vp_penalty_stage(T* b, T* A, double* u, int s, double h, double c) {
    // The penalty -(U - w)/eps enters k on Gamma and Lambda; the stage pass used k = L U there: correct it.
    const double ie = 1.0 / cfg_.penalty;
    auto fix = [&](std::int64_t m, double pen) {
      if (s < 3) {
        A[m] += T(c * pen);
        b[m] += T(h * pen);
      } else {
        b[m] += T(h * pen);
        if constexpr (!kFloat) u[m] = b[m];
      }
    };
    for (std::size_t q = 0; q < d_.gamma.size(); ++q) fix(d_.gamma[q], -ie * (old_g_[q] - w_g_[q]));
    for (std::size_t q = 0; q < d_.gap.size(); ++q) fix(d_.gap[q], -ie * old_l_[q]);
  }

  const Grid& g_;
  const Domain& d_;
  Constraints& c_;
  const NodeFunction* src_;
  FftStepperConfig cfg_;
  int th_;
  Spans spans_;
  BasicAlignedBuffer<T> work_, acc_, base_;
  std::unique_ptr<BasicFftPair<T>> fft_;
  std::vector<T> mult_;
  AlignedBuffer r_;
  bool r_ready_ = false;
  double r_time_ = 0;
  std::vector<double> old_g_, w_g_, old_l_;
};

}  // namespace

bool has_fused_fft_stepper(const FftStepperConfig& cfg) {
  if (cfg.integrator == Integrator::euler) return true;
  if (cfg.integrator == Integrator::rk4) return cfg.method == ConstraintMethod::ec || cfg.precision == Precision::f64;
  return false;
}

std::unique_ptr<Stepper> make_fft_linear_stepper(const Grid& g, const Kernel& k, double nu, const Domain& d,
                                                 Constraints& c, const NodeFunction* source,
                                                 const FftStepperConfig& cfg) {
  if (!has_fused_fft_stepper(cfg)) return nullptr;
  if (cfg.precision == Precision::f32) return std::make_unique<FftLinearStepper<float>>(g, k, nu, d, c, source, cfg);
  return std::make_unique<FftLinearStepper<double>>(g, k, nu, d, c, source, cfg);
}

}  // namespace horizon::diffusion
