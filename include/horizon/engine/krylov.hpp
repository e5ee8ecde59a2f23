// Restarted, right-preconditioned, matrix-free GMRES(m) for the nonsymmetric constrained linear systems.
#pragma once
#include <cstddef>
#include <functional>
#include <vector>

#include "horizon/engine/reduction.hpp"

namespace horizon::engine {

struct KrylovSettings {
  double tol = 1e-8;        ///< stop when ||b - A x||_2 <= tol ||b||_2
  int max_iterations = 500; ///< total inner iterations over all restarts
  int restart = 40;         ///< Krylov basis size m before a restart
};

struct KrylovResult {
  int iterations = 0;             ///< inner iterations (one A apply + one preconditioner apply each)
  double relative_residual = 0;   ///< ||b - A x|| / ||b|| at exit (see Gmres::solve)
  bool converged = false;
};

using LinearMap = std::function<void(const double*, double*)>;

/// GMRES(m) with a persistent workspace: the Krylov basis (up to restart + 1 vectors of n values) and the work
/// vectors are allocated on first use and kept for later solves (a solve that converges in k iterations touches
/// k + 1 basis vectors only). One instance per solver/stepper; not thread safe.
class Gmres {
 public:
  /// n: local unknowns; the inner products sum over the ranks of `reduction` (identity serially).
  Gmres(std::size_t n, const KrylovSettings& s, int threads, const Reduction& reduction = serial_reduction());
  /// Solves A x = b by right-preconditioned GMRES, A M^{-1} y = b, x = M^{-1} y; x holds the initial guess on
  /// entry and the solution on exit. A(in, out) and Minv(in, out) write n values to out. Arnoldi by modified
  /// Gram-Schmidt, least squares by Givens rotations. The residual at entry and at every restart is the true one
  /// (one A apply); when the Arnoldi residual (which equals ||b - A x||_2 in exact arithmetic for right
  /// preconditioning) meets `tol` the solve returns it without a further A apply. Cost: one A + one Minv per
  /// iteration, one A at entry and per restart, one Minv per restart cycle, O(n k) vector work. b = 0 gives x = 0.
  /// tol <= 0: the settings' tolerance. initial_factor > 0 relaxes the target to
  /// ||b - A x||_2 <= max(tol ||b||_2, initial_factor ||b - A x_0||_2) (x_0 the initial guess): a relative
  /// reduction of the initial residual, for solves whose initial guess is already a good predictor.
  KrylovResult solve(const LinearMap& A, const LinearMap& Minv, const double* b, double* x, double tol = -1,
                     double initial_factor = 0);
  const KrylovSettings& settings() const { return s_; }
  /// Values held by the workspace now (basis + work vectors), for tests.
  std::size_t workspace_size() const;

 private:
  double* basis(std::size_t k);
  std::size_t n_;
  KrylovSettings s_;
  int th_;
  std::vector<std::vector<double>> V_;
  std::vector<double> H_, cs_, sn_, g_, y_, w_, z_;
  const Reduction& red_;
};

/// One-shot GMRES (a temporary Gmres workspace): same contract as Gmres::solve with the tolerance of `s`.
KrylovResult gmres(std::size_t n, const LinearMap& A, const LinearMap& Minv, const double* b, double* x,
                   const KrylovSettings& s, int threads);

}  // namespace horizon::engine
