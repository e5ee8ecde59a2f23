// The EC-constrained semi-discrete system on the Omega unknowns: x' = F(x, t) = chi (L E(x, t) + r(t)), its linear part and periodic preconditioner.
#pragma once
#include <cstdint>
#include <vector>

#include "horizon/diffusion/constraints.hpp"
#include "horizon/diffusion/domain.hpp"
#include "horizon/diffusion/fft.hpp"
#include "horizon/diffusion/kernel.hpp"
#include "horizon/diffusion/node_function.hpp"
#include "horizon/diffusion/operator.hpp"

namespace horizon::diffusion {

/// A vector of Omega values, one per entry of Domain::omega (same order), units of u.
using OmegaVector = std::vector<double>;

/// The embedded-constraint system with unknowns x = u on Omega (|Omega| values). E(x, t) is the full padded
/// field: x on Omega, Gamma = c(t) + W x (Constraints::apply), Lambda = 0. Then
///   F(x, t) = [L E(x, t) + r(t)] restricted to Omega   (units of u / time; L = nu L_gamma, the Operator),
/// and, for a linear operator, F(x, t) = J x + F(0, t) with J x = [L E_0(x)]_Omega, E_0 the homogeneous
/// constraint map (W x on Gamma, no data). J does not depend on t (the weights W are fixed).
class EcSystem {
 public:
  EcSystem(const Grid& g, Operator& op, const Domain& d, Constraints& c, const NodeFunction* source, int threads);
  std::size_t size() const { return d_.omega.size(); }
  const Grid& grid() const { return g_; }
  const Domain& domain() const { return d_; }
  int threads() const { return threads_; }

  /// x <- u on Omega.
  void gather(const double* u, double* x) const;
  /// u on Omega <- x, then Gamma from the constraints at time t, Lambda = 0 (u is padded, all nodes).
  void expand(const double* x, double t, double* u);
  /// f <- F(x, t) (one operator apply, one constraint pass).
  void rhs(const double* x, double t, double* f);
  /// f <- F(U, t) for an already constrained padded field U (no constraint pass).
  void rhs_field(const double* U, double t, double* f);
  /// y <- J x (linear operator only): one operator apply on the homogeneous extension.
  void jacobian(const double* x, double* y);
  /// Fused access for steppers that combine stages over Omega in one pass: write the Omega values of the next
  /// evaluation point into field()[omega[q]] (Gamma and Lambda are owned by the system), then apply_field(t)
  /// applies the constraints at t and the operator; F on Omega is then applied()[omega[q]] + source()[omega[q]]
  /// (source() is null without a source). Same result and cost as rhs() without its gather/scatter passes.
  double* field() { return U_.data(); }
  void apply_field(double t);
  const double* applied() const { return LU_.data(); }
  const double* source() const { return src_ ? r_.data() : nullptr; }
  /// f <- F(0, t) (boundary data and source only). When neither the boundary data nor the source depend on t
  /// the first result is cached and later calls copy it (no operator apply).
  void forcing(double t, double* f);
  /// Number of operator applies so far.
  std::int64_t applies() const { return applies_; }

 private:
  void constraints_at(double t);
  Grid g_;
  Operator& op_;
  const Domain& d_;
  Constraints& c_;
  const NodeFunction* src_;
  int threads_;
  AlignedBuffer U_, LU_, r_, g0_;
  std::vector<double> f0_;  // cached F(0) for time-independent data
  bool f0_ready_ = false;
  double t_set_ = -1e300, t_r_ = -1e300, t_g0_ = -1e300;
  bool g0_ready_ = false;
  std::int64_t applies_ = 0;
};

/// Inverse of the periodic operator shifted by a: P^{-1} v = IFFT[(a - b nu (mu_hat_k - beta^N))^{-1} FFT(v)]
/// applied to v extended by 0 outside Omega and restricted back to Omega. With a = 1, b = theta dt it is the
/// inverse of (I - theta dt L_periodic), the preconditioner of the implicit steps; with a = 0, b = 1 it
/// is the inverse of -L_periodic (steady solve), its k = 0 mode (symbol 0) replaced by the smallest
/// nonzero |nu (beta^N - mu_hat_k)|. Cost: one r2c and one c2r of the periodic grid.
class PeriodicPreconditioner {
 public:
  PeriodicPreconditioner(const Grid& g, const Kernel& k, double nu, const Domain& d, int threads, Planner planner);
  void set_shift(double a, double b);
  void apply(const double* v, double* z);

 private:
  Grid g_;
  const Domain& d_;
  int threads_;
  double nu_, beta_;
  std::vector<double> sym_, mult_, dk_;
  double dmin_ = 0;
  AlignedBuffer buf_;
  FftPair fft_;
};

}  // namespace horizon::diffusion
