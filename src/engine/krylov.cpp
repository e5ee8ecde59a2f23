// Restarted right-preconditioned GMRES(m) (modified Gram-Schmidt Arnoldi, Givens rotations), matrix-free, with a
// workspace that persists across solves.
#include "horizon/engine/krylov.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "horizon/engine/fft.hpp"

namespace horizon::engine {
namespace {

double local_dot(const double* a, const double* b, std::int64_t n, int th) {
  double s = 0;
#pragma omp parallel for simd num_threads(th) schedule(static) reduction(+ : s)
  for (std::int64_t i = 0; i < n; ++i) s += a[i] * b[i];
  return s;
}

void axpy(double a, const double* x, double* y, std::int64_t n, int th) {
#pragma omp parallel for simd num_threads(th) schedule(static)
  for (std::int64_t i = 0; i < n; ++i) y[i] += a * x[i];
}

}  // namespace

Gmres::Gmres(std::size_t n, const KrylovSettings& s, int threads, const Reduction& reduction)
    : n_(n), s_(s), th_(resolve_threads(threads)), red_(reduction) {
  const std::size_t m = std::size_t(std::max(1, s_.restart));
  H_.assign((m + 1) * m, 0.0);
  cs_.assign(m, 0.0);
  sn_.assign(m, 0.0);
  g_.assign(m + 1, 0.0);
  y_.assign(m, 0.0);
}

double* Gmres::basis(std::size_t k) {
  while (V_.size() <= k) V_.emplace_back(n_);
  return V_[k].data();
}

std::size_t Gmres::workspace_size() const {
  std::size_t s = w_.size() + z_.size();
  for (const auto& v : V_) s += v.size();
  return s;
}

KrylovResult Gmres::solve(const LinearMap& A, const LinearMap& Minv, const double* b, double* x, double tol_in,
                          double initial_factor) {
  const std::int64_t n = std::int64_t(n_);
  const int th = th_;
  const int m = std::max(1, s_.restart);
  auto dot = [&](const double* a, const double* b2, std::int64_t len, int t) { return red_.sum(local_dot(a, b2, len, t)); };
  const double tol = tol_in > 0 ? tol_in : s_.tol;
  KrylovResult res;
  const double bnorm = std::sqrt(dot(b, b, n, th));
  if (bnorm == 0.0) {
    std::fill(x, x + n, 0.0);
    res.converged = true;
    return res;
  }
  if (w_.size() != n_) {
    w_.assign(n_, 0.0);
    z_.assign(n_, 0.0);
  }
  double* w = w_.data();
  double* z = z_.data();
  auto h = [&](int i, int j) -> double& { return H_[std::size_t(i * m + j)]; };
  double target = tol * bnorm;  // ||b - A x||_2 to reach
  bool first = true;
  while (true) {
    // True residual r = b - A x (at entry and at every restart).
    A(x, w);
    double* r = basis(0);
#pragma omp parallel for num_threads(th) schedule(static)
    for (std::int64_t i = 0; i < n; ++i) r[i] = b[i] - w[i];
    const double beta = std::sqrt(dot(r, r, n, th));
    res.relative_residual = beta / bnorm;
    if (first) target = std::max(target, initial_factor * beta);
    first = false;
    if (beta <= target) {
      res.converged = true;
      return res;
    }
    if (res.iterations >= s_.max_iterations) return res;
    {
      const double inv = 1.0 / beta;
#pragma omp parallel for num_threads(th) schedule(static)
      for (std::int64_t i = 0; i < n; ++i) r[i] *= inv;
    }
    std::fill(g_.begin(), g_.end(), 0.0);
    g_[0] = beta;
    int k = 0;
    bool done = false;
    for (; k < m && res.iterations < s_.max_iterations; ++k) {
      ++res.iterations;
      Minv(basis(std::size_t(k)), z);
      A(z, w);
      for (int i = 0; i <= k; ++i) {
        const double* vi = V_[std::size_t(i)].data();
        h(i, k) = dot(w, vi, n, th);
        axpy(-h(i, k), vi, w, n, th);
      }
      const double hn = std::sqrt(dot(w, w, n, th));
      h(k + 1, k) = hn;
      if (hn > 0 && k + 1 < m) {
        double* v = basis(std::size_t(k + 1));
        const double inv = 1.0 / hn;
#pragma omp parallel for num_threads(th) schedule(static)
        for (std::int64_t i = 0; i < n; ++i) v[i] = w[i] * inv;
      }
      for (int i = 0; i < k; ++i) {
        const double a = cs_[std::size_t(i)] * h(i, k) + sn_[std::size_t(i)] * h(i + 1, k);
        h(i + 1, k) = -sn_[std::size_t(i)] * h(i, k) + cs_[std::size_t(i)] * h(i + 1, k);
        h(i, k) = a;
      }
      const double den = std::hypot(h(k, k), h(k + 1, k));
      cs_[std::size_t(k)] = den > 0 ? h(k, k) / den : 1.0;
      sn_[std::size_t(k)] = den > 0 ? h(k + 1, k) / den : 0.0;
      h(k, k) = den;
      h(k + 1, k) = 0.0;
      g_[std::size_t(k + 1)] = -sn_[std::size_t(k)] * g_[std::size_t(k)];
      g_[std::size_t(k)] = cs_[std::size_t(k)] * g_[std::size_t(k)];
      if (std::abs(g_[std::size_t(k + 1)]) <= target || hn == 0.0) {
        done = true;
        ++k;
        break;
      }
    }
    // y = H^{-1} g (upper triangular k x k), x += M^{-1} V y.
    for (int i = k - 1; i >= 0; --i) {
      double t = g_[std::size_t(i)];
      for (int j = i + 1; j < k; ++j) t -= h(i, j) * y_[std::size_t(j)];
      y_[std::size_t(i)] = h(i, i) != 0.0 ? t / h(i, i) : 0.0;
    }
    {
      const double* v0 = V_[0].data();
      const double y0 = y_[0];
#pragma omp parallel for num_threads(th) schedule(static)
      for (std::int64_t i = 0; i < n; ++i) w[i] = y0 * v0[i];
    }
    for (int j = 1; j < k; ++j) axpy(y_[std::size_t(j)], V_[std::size_t(j)].data(), w, n, th);
    Minv(w, z);
    axpy(1.0, z, x, n, th);
    if (done) {
      // The Arnoldi residual |g_k| is ||b - A x||_2 (right preconditioning); no extra A apply to confirm it.
      res.relative_residual = std::abs(g_[std::size_t(k)]) / bnorm;
      res.converged = true;
      return res;
    }
  }
}

KrylovResult gmres(std::size_t n, const LinearMap& A, const LinearMap& Minv, const double* b, double* x,
                   const KrylovSettings& s, int threads) {
  Gmres solver(n, s, threads);
  return solver.solve(A, Minv, b, x);
}

}  // namespace horizon::engine
