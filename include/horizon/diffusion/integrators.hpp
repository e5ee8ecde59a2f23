// Factory and shared configuration of the stabilized explicit (RKL2), implicit (CN, BE, BDF2) and steady FCBM-EC solvers.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "horizon/diffusion/constraints.hpp"
#include "horizon/diffusion/domain.hpp"
#include "horizon/diffusion/fft.hpp"
#include "horizon/diffusion/kernel.hpp"
#include "horizon/diffusion/krylov.hpp"
#include "horizon/diffusion/node_function.hpp"
#include "horizon/diffusion/operator.hpp"
#include "horizon/diffusion/stepper.hpp"

namespace horizon::diffusion {

/// A Stepper that also reports its work (stages, Krylov iterations, accepted/rejected steps) for summary.json.
class ReportingStepper : public Stepper {
 public:
  virtual nlohmann::json report() const = 0;
};

/// Settings of the integrators built here. `dt` is the step of the fixed-step methods and the output interval
/// (macro step) of the adaptive one: step(u, n) always advances u from n dt to (n + 1) dt.
struct AdvancedConfig {
  std::string integrator;  ///< rkl2 | cn | backward_euler | bdf2 | steady
  double dt = 0;           ///< time units
  double rate = 0;         ///< spectral-radius bound of F (1/time), stiffness_rate(); rkl2 picks s from it
  double safety = 0.9;     ///< rkl2: stages so that rate dt / safety <= (s^2 + s - 2)/2
  int stages = 0;          ///< rkl2: a fixed stage count (0: the smallest stable one); must not be below it
  bool adaptive = false;   ///< bdf2, rkl2: variable steps controlled by rtol/atol (deck: bdf2 only so far)
  double rtol = 1e-4, atol = 1e-6;
  double dt_initial = 0;   ///< adaptive: first trial step (0: bdf2 1e-3 dt, rkl2 min(dt, 1/rate))
  KrylovSettings krylov;
  int threads = 0;
  Planner planner = Planner::measure;
};

/// The integrator names handled by make_advanced_stepper (the deck's time.integrator values besides euler, rk4).
const std::vector<std::string>& advanced_integrators();
/// Is `name` implicit (needs a linear operator, uses GMRES)?
bool is_implicit_integrator(const std::string& name);

/// Builds the stepper for cfg.integrator over the EC system of (op, d, c, source); the kernel and nu give the
/// periodic preconditioner of the implicit and steady solvers. EC only (the VP penalty is not supported here).
std::unique_ptr<ReportingStepper> make_advanced_stepper(const Grid& g, Operator& op, const Kernel& k, double nu,
                                                        const Domain& d, Constraints& c, const NodeFunction* source,
                                                        const AdvancedConfig& cfg);

}  // namespace horizon::diffusion
