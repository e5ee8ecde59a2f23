// The rational exponential integrator for the linear EC system with time-independent data: each step is the exact
// solution of x' = J x + F(0) over the step, exp(h J) through a Caratheodory-Fejer (CF) rational approximation.
#pragma once
#include "horizon/diffusion/common.hpp"

#include <complex>
#include <memory>
#include <vector>

#include "horizon/diffusion/stepper.hpp"

namespace horizon::diffusion {

/// r(z) = r_inf + sum_j c_j / (z - w_j) + conj, the type (n, n) CF approximation of exp(z) on (-inf, 0]
/// (Trefethen, Weideman & Schmelzer, BIT 46 (2006); max |r(x) - e^x| over x <= 0 is max_error, about 9.28903^-n).
/// `poles` and `residues` hold the n/2 poles with Im w_j > 0 (the others are their conjugates).
struct CfApproximation {
  int degree = 0;
  double r_inf = 0;
  double max_error = 0;  ///< measured on 1e5 points of [-1e5, 0] by tools/cf_exponential.py
  std::vector<std::complex<double>> poles, residues;
};

/// The tabulated approximations, degree 2, 4, ..., 14 (src/diffusion/cf_exponential_table.cpp, generated).
const std::vector<CfApproximation>& cf_table();
/// The approximation of `degree`; throws std::out_of_range when it is not tabulated.
const CfApproximation& cf_approximation(int degree);

class EcSystem;

/// The rational exponential jump over [t, t + h] for x' = J x + f0 (J the linear EC operator, f0 = F(0) constant):
///   x(t + h) = e^{hJ} x + J^{-1}(e^{hJ} - I) f0 ~= r_inf x + 2 Re sum_j c_j (hJ - w_j)^{-1} (x + (h / w_j) f0)
/// (the partial fractions of r(hJ); the dropped term (r(0) - 1) J^{-1} f0 is within max_error of the steady state).
/// Error: max_error |x| for a normal J (no time-step error: the result does not depend on how the span is cut).
/// Each pole is one complex shifted solve, GMRES on the real 2|Omega| system [[hJ - a, b], [-b, hJ - a]] (w = a + ib),
/// preconditioned by the periodic inverse (-h nu (beta - mu_hat_k) - w)^{-1} (two r2c + two c2r); per iteration 2
/// operator applies + 1 preconditioner (4 FFT pairs). Plans its transforms when constructed.
class RationalExponential {
 public:
  RationalExponential(EcSystem& sys, int degree, const KrylovSettings& krylov);
  ~RationalExponential();
  /// out <- x(t + h) from x (Omega vectors; f0 = F(0)). warm: start each pole's solve from its solution of the last
  /// call (same h), else from 0. Throws RuntimeError when a solve does not reach solver.tol.
  void jump(const double* x, const double* f0, double h, double* out, bool warm);
  /// rational_degree, rational_max_error, rational_solves, rational_iterations_total/max.
  nlohmann::json report() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> p_;
};

/// time.integrator: exponential: every step one RationalExponential jump (time.rational_degree, GMRES to solver.tol),
/// warm-started from the last step's pole solutions when time.dt repeats. For data constant in t (checked by the spec).
std::unique_ptr<Stepper> make_exponential_stepper(DiffusionSystem& sys, const IntegratorConfig& cfg);

}  // namespace horizon::diffusion
