// Fused FFT time steppers for the linear operator (Euler EC/VP, RK4 EC) in double or float: the fewest passes over memory.
#pragma once
#include <cstdint>
#include <memory>

#include "horizon/diffusion/constraints.hpp"
#include "horizon/diffusion/domain.hpp"
#include "horizon/diffusion/fft.hpp"
#include "horizon/diffusion/kernel.hpp"
#include "horizon/diffusion/node_function.hpp"
#include "horizon/diffusion/stepper.hpp"

namespace horizon::diffusion {

struct FftStepperConfig {
  Integrator integrator = Integrator::euler;
  ConstraintMethod method = ConstraintMethod::ec;
  double dt = 0;       ///< time step (time units)
  double penalty = 0;  ///< VP epsilon (time units)
  int threads = 0;     ///< 0: all cores
  Planner planner = Planner::measure;
  Precision precision = Precision::f64;
};

/// True when make_fft_linear_stepper has a fused path for this combination: Euler with EC or VP, RK4 with EC
/// (double or float); RK4 with VP in double only. Other integrators (and the nonlinear operator) use make_stepper.
bool has_fused_fft_stepper(const FftStepperConfig& cfg);

/// The linear FFT operator and the time update fused. The kernel spectrum is real and pre-scaled once:
///   Euler: m_k = (1 - nu dt beta^N + nu dt dV mu_hat_k) / N, so c2r(m r2c(u)) IS u + dt L u;
///   RK4:   m_k = nu (dV mu_hat_k - beta^N) / N, so c2r(m r2c(U)) is L U.
/// Per Euler step (double): r2c in place on the state u itself (the caller's fftw_malloc'd padded array,
/// grid.padded_size() doubles), one pass over the half spectrum, c2r in place, then only O(|Gamma| + |Lambda|)
/// work (constraints, gap zeros) — plus one pass over Omega when there is a source. Float with EC keeps the state
/// in float (owns_state(): the caller's double u is written only by sync(), e.g. at output times), so a float
/// Euler step is the same passes at half the bytes; float VP writes the double state every step. Returns nullptr when
/// !has_fused_fft_stepper(cfg).
std::unique_ptr<Stepper> make_fft_linear_stepper(const Grid& g, const Kernel& k, double nu, const Domain& d,
                                                 Constraints& c, const NodeFunction* source,
                                                 const FftStepperConfig& cfg);

}  // namespace horizon::diffusion
