// Restarted, right-preconditioned, matrix-free GMRES(m) for the nonsymmetric constrained linear systems.
#pragma once
#include <cstddef>
#include <functional>

namespace horizon::diffusion {

struct KrylovSettings {
  double tol = 1e-8;        ///< stop when ||b - A x||_2 <= tol ||b||_2
  int max_iterations = 500; ///< total inner iterations over all restarts
  int restart = 40;         ///< Krylov basis size m before a restart
};

struct KrylovResult {
  int iterations = 0;             ///< inner iterations (one A apply + one preconditioner apply each)
  double relative_residual = 0;   ///< ||b - A x|| / ||b|| at exit (recomputed from the true residual)
  bool converged = false;
};

/// Solves A x = b (n unknowns) by GMRES(m) with right preconditioning, A M^{-1} y = b, x = M^{-1} y; x holds
/// the initial guess on entry and the solution on exit. A(in, out) and Minv(in, out) write n values to out.
/// Arnoldi by modified Gram-Schmidt, least squares by Givens rotations; the residual tested at a restart is the
/// true one. Cost per iteration: one A, one Minv, O(n m) vector work. b = 0 gives x = 0.
KrylovResult gmres(std::size_t n, const std::function<void(const double*, double*)>& A,
                   const std::function<void(const double*, double*)>& Minv, const double* b, double* x,
                   const KrylovSettings& s, int threads);

}  // namespace horizon::diffusion
