// Second-order Runge-Kutta-Legendre super-time-stepping (Meyer, Balsara & Aslam 2014) for the EC system.
#pragma once
#include "horizon/diffusion/common.hpp"
#include <cmath>
#include <map>
#include <memory>
#include <vector>

#include "horizon/diffusion/ec_system.hpp"
#include "horizon/diffusion/stepper.hpp"

namespace horizon::diffusion {

/// The most RKL2 stages one step may take (a step that needs more is far past any useful step size).
inline constexpr int kMaxRkl2Stages = 100000;

/// Number of RKL2 stages s >= 2 for a step dt (time) on an operator with spectral radius `rate` (1/time):
/// the smallest s with rate dt / safety <= (s^2 + s - 2)/2 (RKL2's real stability interval). Throws RuntimeError
/// when s would exceed kMaxRkl2Stages (decks are refused earlier, at time.dt).
int rkl2_stages(double rate, double dt, double safety);

/// Local error constant C_s of the s-stage RKL2 step on linear problems: y_1 - u(h) = C_s h^3 u''' + O(h^4);
/// 1/6 at s = 2, decreasing to about 0.056 for large s.
double rkl2_error_constant(int s);

/// One RKL2 step on the EC system, shared by the rkl2 stepper and the explicit start of adaptive BDF2.
/// Each stage is one pass over Omega that reads F(Y_{j-1}) from the operator output and writes Y_j both to its
/// vector and into EcSystem::field(), so a stage costs one operator apply and one constraint pass, no gathers.
class Rkl2Step {
 public:
  Rkl2Step(EcSystem& sys, double rate, double safety);
  /// Stages with double transforms also with `precision: float` (EcSystem::apply_field(t, true)); otherwise,
  /// with EcSystem::single(), the stages write the system's float field.
  void set_precise_stages(bool on) { precise_stages_ = on; }
  /// Float stages of a linear EC system with data constant in time (EcSystem::increments()) carry and transform the
  /// increments d_j = Y_j - Y_0 (F(Y_j) = F(Y_0) + L(E_0 d_j + D(t_j) - D(t_0)): the float round-off is relative
  /// to |d|, about h |F|, instead of |Y|, and a stage pass reads two float stage vectors, the float field and F(Y_0)
  /// instead of four double vectors and the field). On by default; off: the stages carry Y_j (as with double stages).
  void set_increment_form(bool on) { increments_ = on; }
  /// Smallest stable stage count for a step h.
  int stages(double h) const { return rkl2_stages(rate_, h, safety_); }
  /// Y_s of one step of size h with s stages from y0 at time t, f0 = F(y0, t); the pointer (an internal buffer, or
  /// `out` when given: an |Omega| vector other than y0 and f0) stays valid until the next call. Y_s is also left in
  /// the system's field (field_f() when the stages are float; its increment Y_s - y0 in the increment form).
  const double* take(const double* y0, const double* f0, double t, double h, int s, double* out = nullptr);
  /// f <- F(Y_s, t) for the Y_s of the last take (one apply, no scatter; the stages' precision).
  void rhs_of_last(double t, double* f);
  /// Local error estimate of the s-stage step y0 -> y (f0 = F(y0), f1 = F(y)), as max_i |est_i| / (atol + rtol
  /// max(|y0_i|, |y_i|)): est = C_s [12 (y0 - y) + 6 h (f0 + f1)], the bracket = h^3 u_ttt + O(h^4) (the
  /// estimate of Sommeijer, Shampine & Verwer 1997, there with C = 1/15), C_s = rkl2_error_constant(s).
  /// rms: the root mean square of the scaled estimate over all Omega nodes (the WRMS norm of CVODE and most ODE
  /// codes) instead of its maximum.
  /// With a lift (EcSystem::lift()) and the step's start time t the scale is max(|u0_i|, |u_i|), u = v + W.
  double error_ratio(const double* y0, const double* f0, const double* y, const double* f1, double h, int s,
                     double rtol, double atol, bool rms = false, double t = std::nan("")) const;

 private:
  struct Coefficients {
    std::vector<double> mu, nu, mt, gt, ct;
  };
  const Coefficients& coefficients(int s);
  bool float_field() const;  // the stages write EcSystem::field_f() (single(), not precise)
  // Float field of a linear EC system with data constant in time (EcSystem::increments()): the stages carry
  // d_j = Y_j - Y_0 in float and transform d_j (take_increments), not Y_j.
  bool increment_form() const;
  const double* take_increments(const double* y0, const double* f0, double t, double h, int s, double* out);
  template <class T>
  const double* take_on(T* U, const double* y0, const double* f0, double t, double h, int s, double* out);
  template <class T>
  const T* applied() const;
  template <class T>
  void last_rhs(const T* LU, double* f) const;
  EcSystem& sys_;
  double rate_, safety_;
  bool precise_stages_ = false, increments_ = true;
  std::map<int, Coefficients> cache_;
  std::vector<double> a_, b_;
  std::vector<float> da_, db_;  // increment form: d_{j-1}, d_{j-2}
  double inc_t0_ = 0;           // increment form: the last take's t and F(Y_0) (rhs_of_last adds to it)
  const double* inc_f0_ = nullptr;
};

/// RKL2 stepper: s stages, each one evaluation of F (one operator apply, i.e. one FFT pair for the linear kernel,
/// four or two convolutions for the nonlinear one), the EC constraints applied to every stage at its stage time
/// t + c_j dt. Second order in dt; stable for rate dt <= (s^2+s-2)/2; no linear solves. Works with any operator.
///
/// Adaptive (cfg.adaptive): each step(u, t, dt) takes one accepted step h <= dt chosen by Rkl2Step::error_ratio <= 1
/// (the estimate scaled to the step's own error constant); each step uses the smallest stable s for its h (so small
/// steps in the initial layer cost 2-3 stages), F(y_{n+1}) of an accepted step is the next step's first stage (no
/// extra apply), h_new = h min(2, max(0.2, 0.8 err^{-1/3})), a rejected step is repeated with
/// h max(0.1, min(0.9, 0.8 err^{-1/3})). Steps are at most cfg.dt; a step that would leave less than half a step
/// before the run loop's next landing time takes half the remainder. First trial step: cfg.dt_initial, else
/// min(dt, 1/rate). The state lives in the Omega unknowns between steps (sync writes u).
std::unique_ptr<Stepper> make_rkl2_stepper(DiffusionSystem& sys, const IntegratorConfig& cfg);

}  // namespace horizon::diffusion
