// The discrete peridynamic diffusion operators nu * L u: FFT convolution (eqs. 30, 34) and direct meshfree quadrature.
#pragma once
#include "horizon/diffusion/common.hpp"
#include <memory>
#include <optional>

#include "horizon/core/expression.hpp"
#include "horizon/engine/convolution.hpp"
#include "horizon/engine/fft.hpp"
#include "horizon/core/grid.hpp"
#include "horizon/diffusion/kernel.hpp"

namespace horizon::diffusion {

/// Nonlinear kernel of eq. 12: gamma = (f h' + f' h)/2 * omega, with f, h expressions over
/// node_variables() (x, y, z, u, t, delta, nu). The kernel passed with it is omega (eq. 58 includes its 0.2).
struct NonlinearSpec {
  Expression f;
  Expression h;
};

/// All operators compute Lu = nu * L_gamma u (units of u per time) on a padded array of the grid;
/// the padding of Lu is set to 0. Linear: L = L_mu of eq. 28 (= eq. 30 by FFT). Nonlinear: eq. 13 (= eq. 34 by FFT).
class Operator {
 public:
  virtual ~Operator() = default;
  virtual void apply(const double* u, double* Lu, double t) = 0;
  /// beta^N of the kernel (eq. 31), 1/time after multiplying by nu.
  virtual double beta() const = 0;
  virtual const Grid& grid() const = 0;
};

/// FFT convolution operator (eq. 30 / 34). The kernel spectrum is computed once, real and pre-scaled by
/// Delta V / N; plans are made once (FFTW_MEASURE by default) with `threads` threads (0: all cores).
/// Linear: one r2c + one c2r per apply. Nonlinear: four convolutions, two when f and h have the same text (eq. 61).
std::unique_ptr<Operator> make_fft_operator(const Grid& g, const Kernel& k, double nu,
                                            std::optional<NonlinearSpec> nonlinear, int threads,
                                            Planner planner = Planner::measure);

/// The linear operator of eq. 30 with float transforms (deck `precision: float`, serial): u (double) rounded to float,
/// fftwf r2c, the float multiplier nu (dV mu_hat_k - beta^N)/N (computed in double, then rounded), c2r, widened back
/// to double in Lu. Relative error of Lu about 1e-7 of max|nu beta u|; about half the bytes of the double apply.
/// apply_in_place works on a float field instead: U <- nu L U on the padded float array, one fftwf r2c and c2r in
/// place, no rounding or widening pass (the r2c padding columns are left undefined).
class FloatFieldOperator : public Operator {
 public:
  virtual void apply_in_place(float* U) = 0;
};
std::unique_ptr<FloatFieldOperator> make_float_fft_operator(const Grid& g, const Kernel& k, double nu, int threads,
                                                            Planner planner = Planner::measure);

/// The same operator on a convolution backend (serial FFTW or FFTW-MPI slabs): `local` is the grid of the arrays apply()
/// sees (this process's part), `symbol` = dV Re DFT(mu^N) in the backend's multiplier order (Convolution::transform_real
/// times dV), `beta` = beta^N of the whole grid.
std::unique_ptr<Operator> make_fft_operator(const Grid& local, std::unique_ptr<Convolution> conv,
                                            const std::vector<double>& symbol, double beta, double delta, double nu,
                                            std::optional<NonlinearSpec> nonlinear, int threads);

/// Direct meshfree operator: one-point quadrature over the same nodes (eq. 28), neighbour offsets with
/// mu != 0 precomputed, periodic wrap. Cost O(N * family size).
std::unique_ptr<Operator> make_direct_operator(const Grid& g, const Kernel& k, double nu,
                                               std::optional<NonlinearSpec> nonlinear, int threads);

}  // namespace horizon::diffusion
