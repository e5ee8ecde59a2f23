// Restarted right-preconditioned GMRES(m) (modified Gram-Schmidt Arnoldi, Givens rotations), matrix-free.
#include "horizon/diffusion/krylov.hpp"

#include <cmath>
#include <cstdint>
#include <vector>

#include "horizon/diffusion/fft.hpp"

namespace horizon::diffusion {
namespace {

double dot(const double* a, const double* b, std::int64_t n, int th) {
  double s = 0;
#pragma omp parallel for num_threads(th) schedule(static) reduction(+ : s)
  for (std::int64_t i = 0; i < n; ++i) s += a[i] * b[i];
  return s;
}

void axpy(double a, const double* x, double* y, std::int64_t n, int th) {
#pragma omp parallel for num_threads(th) schedule(static)
  for (std::int64_t i = 0; i < n; ++i) y[i] += a * x[i];
}

}  // namespace

KrylovResult gmres(std::size_t nn, const std::function<void(const double*, double*)>& A,
                   const std::function<void(const double*, double*)>& Minv, const double* b, double* x,
                   const KrylovSettings& s, int threads) {
  const int th = resolve_threads(threads);
  const std::int64_t n = std::int64_t(nn);
  const int m = std::max(1, s.restart);
  KrylovResult res;
  const double bnorm = std::sqrt(dot(b, b, n, th));
  if (bnorm == 0.0) {
    for (std::int64_t i = 0; i < n; ++i) x[i] = 0.0;
    res.converged = true;
    return res;
  }
  std::vector<std::vector<double>> V(std::size_t(m + 1), std::vector<double>(nn));
  const std::size_t mm = std::size_t(m);
  std::vector<double> H((mm + 1) * mm), cs(mm), sn(mm), g(mm + 1), y(mm), w(nn), z(nn);
  auto h = [&](int i, int j) -> double& { return H[std::size_t(i * m + j)]; };
  while (true) {
    // True residual r = b - A x.
    A(x, w.data());
    double* r = V[0].data();
#pragma omp parallel for num_threads(th) schedule(static)
    for (std::int64_t i = 0; i < n; ++i) r[i] = b[i] - w[std::size_t(i)];
    double beta = std::sqrt(dot(r, r, n, th));
    res.relative_residual = beta / bnorm;
    if (beta <= s.tol * bnorm) {
      res.converged = true;
      return res;
    }
    if (res.iterations >= s.max_iterations) return res;
    for (std::int64_t i = 0; i < n; ++i) r[i] /= beta;
    std::fill(g.begin(), g.end(), 0.0);
    g[0] = beta;
    int k = 0;
    for (; k < m && res.iterations < s.max_iterations; ++k) {
      ++res.iterations;
      Minv(V[std::size_t(k)].data(), z.data());
      A(z.data(), w.data());
      for (int i = 0; i <= k; ++i) {
        h(i, k) = dot(w.data(), V[std::size_t(i)].data(), n, th);
        axpy(-h(i, k), V[std::size_t(i)].data(), w.data(), n, th);
      }
      double hn = std::sqrt(dot(w.data(), w.data(), n, th));
      h(k + 1, k) = hn;
      if (hn > 0) {
        double* v = V[std::size_t(k + 1)].data();
        const double inv = 1.0 / hn;
#pragma omp parallel for num_threads(th) schedule(static)
        for (std::int64_t i = 0; i < n; ++i) v[i] = w[std::size_t(i)] * inv;
      }
      for (int i = 0; i < k; ++i) {
        double a = cs[std::size_t(i)] * h(i, k) + sn[std::size_t(i)] * h(i + 1, k);
        h(i + 1, k) = -sn[std::size_t(i)] * h(i, k) + cs[std::size_t(i)] * h(i + 1, k);
        h(i, k) = a;
      }
      double den = std::hypot(h(k, k), h(k + 1, k));
      cs[std::size_t(k)] = den > 0 ? h(k, k) / den : 1.0;
      sn[std::size_t(k)] = den > 0 ? h(k + 1, k) / den : 0.0;
      h(k, k) = den;
      h(k + 1, k) = 0.0;
      g[std::size_t(k + 1)] = -sn[std::size_t(k)] * g[std::size_t(k)];
      g[std::size_t(k)] = cs[std::size_t(k)] * g[std::size_t(k)];
      if (std::abs(g[std::size_t(k + 1)]) <= s.tol * bnorm || hn == 0.0) {
        ++k;
        break;
      }
    }
    // y = H^{-1} g (upper triangular k x k), x += M^{-1} V y.
    for (int i = k - 1; i >= 0; --i) {
      double t = g[std::size_t(i)];
      for (int j = i + 1; j < k; ++j) t -= h(i, j) * y[std::size_t(j)];
      y[std::size_t(i)] = h(i, i) != 0.0 ? t / h(i, i) : 0.0;
    }
    std::fill(w.begin(), w.end(), 0.0);
    for (int j = 0; j < k; ++j) axpy(y[std::size_t(j)], V[std::size_t(j)].data(), w.data(), n, th);
    Minv(w.data(), z.data());
    axpy(1.0, z.data(), x, n, th);
  }
}

}  // namespace horizon::diffusion
