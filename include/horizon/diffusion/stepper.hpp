// Time integration of the masked system (eqs. 40-45 EC, B.2-B.3 VP): forward Euler and classical RK4, and stability limits.
#pragma once
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "horizon/diffusion/constraints.hpp"
#include "horizon/diffusion/domain.hpp"
#include "horizon/diffusion/fft.hpp"
#include "horizon/diffusion/kernel.hpp"
#include "horizon/diffusion/node_function.hpp"
#include "horizon/diffusion/operator.hpp"

namespace horizon::diffusion {

enum class Integrator { euler, rk4 };
enum class ConstraintMethod { ec, vp };

/// Stability constant c of the integrator on the negative real axis: Euler 2, RK4 2.785.
double stability_constant(Integrator i);

/// Spectral radius bound (1/time) of the linear part: nu * F * (beta^N - min_k mu_hat_k) (+ 1/epsilon for VP),
/// with mu_hat the discrete symbol (kernel_symbol) and F = 1 for the linear operator (max |f| max |h| for eq. 12).
/// The largest stable dt is stability_constant / rate; eq. 46 (dt <= 1/(nu beta)) is a sufficient bound.
double stiffness_rate(const Grid& g, const Kernel& k, double nu, double nonlinear_factor, ConstraintMethod m,
                      double penalty);

/// The blow-up bound of the output-time solution check is this factor times the largest of 1, max|u0|, the
/// boundary data and t_final max|source| (docs/reliability.md): far above what the maximum principle allows a stable
/// run, reached within a few dozen steps by an unstable one (whose error grows geometrically).
inline constexpr double kBlowupFactor = 1e6;

/// Advances the nodal field u (padded layout, all nodes) by one step dt from t_n = n dt.
class Stepper {
 public:
  virtual ~Stepper() = default;
  /// Puts u (Omega values set) into the constrained initial state: Gamma from the constraints at t0, Lambda = 0.
  virtual void initialize(double* u, double t0) = 0;
  virtual void step(double* u, std::int64_t n) = 0;
  /// Continues from a saved state u (already constrained): no constraint is re-applied.
  virtual void resume(double* u) = 0;
  /// Steppers that keep the state in storage of their own (a device, a float copy) leave u behind in step();
  /// sync(u) then writes the current state into u (padded layout). Default: u is always current.
  virtual bool owns_state() const { return false; }
  virtual void sync(double* u) { (void)u; }
  /// The current values at the given padded indices; u is the caller's array (read unless owns_state()).
  virtual std::vector<double> gather(const double* u, const std::vector<std::int64_t>& nodes) {
    std::vector<double> v;
    v.reserve(nodes.size());
    for (std::int64_t n : nodes) v.push_back(u[n]);
    return v;
  }
};

struct StepperConfig {
  Integrator integrator = Integrator::euler;
  ConstraintMethod method = ConstraintMethod::ec;
  double dt = 0;
  double penalty = 0;  ///< VP epsilon
  int threads = 0;
};

/// Generic stepper over any Operator. EC (eq. 45): Omega updated, then Gamma rebuilt from the NEW Omega
/// values at t + dt (RK4: constraints applied to every stage at its time). VP (eq. B.3): all nodes evolve,
/// penalised toward w, w built from the current Omega values.
std::unique_ptr<Stepper> make_stepper(const Grid& g, Operator& op, const Domain& d, Constraints& c,
                                      const NodeFunction* source, const StepperConfig& cfg);

/// The fast path for the linear operator with EC and forward Euler in double (make_fft_linear_stepper of
/// fft_stepper.hpp with its defaults): r2c in place on u, one pass over the half spectrum by the real symbol
/// (1 - nu dt beta^N + nu dt dV mu_hat)/N, c2r in place, then the O(|Gamma|) constraint pass.
std::unique_ptr<Stepper> make_fused_euler_ec(const Grid& g, const Kernel& k, double nu, const Domain& d,
                                             Constraints& c, const NodeFunction* source, double dt, int threads,
                                             Planner planner);

}  // namespace horizon::diffusion
