// Second-order Runge-Kutta-Legendre super-time-stepping (Meyer, Balsara & Aslam 2014) for the EC system.
#pragma once
#include <memory>

#include "horizon/diffusion/ec_system.hpp"
#include "horizon/diffusion/integrators.hpp"

namespace horizon::diffusion {

/// Number of RKL2 stages s >= 2 for a step dt (time) on an operator with spectral radius `rate` (1/time):
/// the smallest s with rate dt / safety <= (s^2 + s - 2)/2 (RKL2's real stability interval).
int rkl2_stages(double rate, double dt, double safety);

/// RKL2 stepper: s stages, each one evaluation of F (one operator apply, i.e. one FFT pair for the linear kernel,
/// four or two convolutions for the nonlinear one), the EC constraints applied to every stage at its stage time
/// t + c_j dt. Second order in dt; stable for rate dt <= (s^2+s-2)/2; no linear solves. Works with any Operator.
std::unique_ptr<ReportingStepper> make_rkl2_stepper(EcSystem& sys, const AdvancedConfig& cfg);

}  // namespace horizon::diffusion
