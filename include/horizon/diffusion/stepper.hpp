// The diffusion stepper contract, its configuration, and the one integrator table (names, kinds, backends, work vectors).
#pragma once
#include "horizon/diffusion/common.hpp"

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "horizon/diffusion/spec.hpp"
#include "horizon/engine/backend.hpp"
#include "horizon/engine/krylov.hpp"
#include "horizon/engine/stepper.hpp"

namespace horizon::diffusion {

class DiffusionSystem;

/// The stepper contract (engine::BasicStepper) on the padded state u of the system's local grid.
class Stepper : public engine::BasicStepper<double*> {
 public:
  /// The current state (at the run loop's time t) at local padded indices (probes). Default: sync(u, t), then read u.
  virtual std::vector<double> gather(double* u, double t, const std::vector<std::int64_t>& nodes);
};

/// What a stepper is built with: the spec's time settings plus what the system derived.
struct IntegratorConfig {
  std::string integrator = "euler";  ///< a row of integrator_table()
  double dt = 0;                     ///< fixed step; adaptive: the largest step
  double rate = 0;                   ///< spectral-radius bound of F (1/time) (stiffness_rate)
  double safety = 0.9;               ///< rkl2: stages with rate dt / safety <= (s^2 + s - 2)/2
  int stages = 0;                    ///< rkl2: a fixed stage count (0: the smallest stable one)
  int rational_degree = 8;           ///< exponential: the CF degree (time.rational_degree)
  bool adaptive = false;             ///< rkl2, bdf2: steps chosen by rtol/atol
  double rtol = 1e-4, atol = 1e-6;
  bool rms = false;                  ///< adaptive: the error norm is the RMS over Omega (time.error_norm: rms), else the max
  double dt_initial = 0;             ///< adaptive: first trial step (0: bdf2 1e-3 dt, rkl2 min(dt, 1/rate))
  KrylovSettings krylov;
  ConstraintMethod method = ConstraintMethod::ec;
  double penalty = 0;                ///< VP epsilon
  Precision precision = Precision::f64;
  bool fused = false;                ///< take the fused FFT variant (linear fft operator)
  bool lift = false;                 ///< bdf2: integrate v = u - W, W the exact box solution (time.lift: box)
};
IntegratorConfig integrator_config(const DiffusionSpec& spec);

enum class IntegratorKind { explicit_rk, stabilized, implicit, steady };

/// One row of the integrator table: everything the schema, the preflight and the factory need to know about a method.
struct IntegratorInfo {
  std::string name;
  IntegratorKind kind = IntegratorKind::explicit_rk;
  double stability = 0;      ///< explicit: the stability interval on the negative real axis (dt rate <= stability)
  bool adaptive = false;     ///< accepts time.rtol/atol
  bool nonlinear = true;     ///< works with the nonlinear operator (implicit solves need the linear one)
  bool vp = false;           ///< supports constraint.method: vp
  bool float_fused = false;  ///< precision: float through its fused FFT variant
  std::vector<engine::Backend> backends;
  std::string fused;         ///< the fused variants (docs)
  /// Work vectors the stepper allocates (memory model): padded-size arrays and |Omega| vectors; the adaptive variant's.
  int padded_vectors = 0, omega_vectors = 0, omega_vectors_adaptive = 0;
  std::string doc;
  std::unique_ptr<Stepper> (*make)(DiffusionSystem&, const IntegratorConfig&) = nullptr;
};

/// The integrators, in the order `horizon list` and the docs show them. Adding one: a file with its stepper and a make
/// function, and a row here (docs/architecture.md, "Adding an integrator").
const std::vector<IntegratorInfo>& integrator_table();
/// The row of `name`; throws std::out_of_range for an unknown name.
const IntegratorInfo& integrator_info(const std::string& name);
/// The names of the rows (the schema's time.integrator choices, without "steady", which is time.mode: steady).
std::vector<std::string> integrator_names();

/// Builds the stepper of cfg.integrator for the system (its fused variant when cfg.fused and the backend has one).
std::unique_ptr<Stepper> make_stepper(DiffusionSystem& sys, const IntegratorConfig& cfg);

/// Spectral radius bound (1/time) of the linear part: nu F (beta^N - min_k mu_hat_k) (+ 1/epsilon for VP), mu_hat the
/// discrete symbol (kernel_symbol), F = 1 for the linear operator (max |f| max |h| for eq. 12). The largest stable
/// explicit dt is stability / rate; eq. 46 (dt <= 1/(nu beta)) is a sufficient bound.
double stiffness_rate(const Grid& g, const Kernel& k, double nu, double nonlinear_factor, ConstraintMethod m,
                      double penalty);

/// The blow-up bound of the solution check is this factor times the largest of 1, max|u0|, the boundary data and
/// t_final max|source| (docs/reliability.md).
inline constexpr double kBlowupFactor = 1e6;

}  // namespace horizon::diffusion
