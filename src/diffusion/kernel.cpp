// Kernel evaluation, sampling on the periodic grid (minimum image), beta^N (eq. 31) and the discrete symbol.
#include "horizon/diffusion/kernel.hpp"

#include <cmath>
#include <numbers>

#include "horizon/diffusion/fft.hpp"

namespace horizon::diffusion {

Kernel::Kernel(KernelType type, double delta, double c, std::optional<Expression> expr)
    : type_(type), delta_(delta), c_(c), expr_(std::move(expr)) {}

double Kernel::operator()(double r) const {
  // Tolerance so that nodes exactly on the horizon sphere are counted the same way on every axis.
  if (r > delta_ * (1 + 1e-12)) return 0.0;
  switch (type_) {
    case KernelType::conic: return c_ * std::max(0.0, 1.0 - r / delta_);
    case KernelType::constant: return c_;
    case KernelType::inverse_square:
      if (r == 0.0) return 0.0;
      return c_ * 9.0 / (2.0 * std::numbers::pi * delta_ * delta_ * delta_ * r * r);
    case KernelType::expression: {
      double v = (*expr_)({r, delta_});
      if (r == 0.0 && !std::isfinite(v)) return 0.0;
      return v;
    }
  }
  return 0.0;
}

double periodic_offset(const Grid& g, int a, std::int64_t i) {
  std::int64_t n = g.cells[a];
  std::int64_t k = i <= n / 2 ? i : i - n;
  return double(k) * g.spacing[a];
}

std::vector<double> sample_kernel(const Grid& g, const Kernel& k) {
  std::vector<double> mu(g.padded_size(), 0.0);
  for (std::int64_t l = 0; l < g.cells[2]; ++l) {
    double z = g.dim > 2 ? periodic_offset(g, 2, l) : 0.0;
    for (std::int64_t j = 0; j < g.cells[1]; ++j) {
      double y = g.dim > 1 ? periodic_offset(g, 1, j) : 0.0;
      for (std::int64_t i = 0; i < g.cells[0]; ++i) {
        double x = periodic_offset(g, 0, i);
        mu[g.padded_index(i, j, l)] = k(std::sqrt(x * x + y * y + z * z));
      }
    }
  }
  return mu;
}

double discrete_beta(const Grid& g, const Kernel& k) {
  std::vector<double> mu = sample_kernel(g, k);
  double s = 0;  // the same nodes and order for every caller: deterministic
  for (std::int64_t l = 0; l < g.cells[2]; ++l)
    for (std::int64_t j = 0; j < g.cells[1]; ++j)
      for (std::int64_t i = 0; i < g.cells[0]; ++i) s += mu[g.padded_index(i, j, l)];
  return s * g.cell_volume();
}

std::vector<double> kernel_symbol(const Grid& g, const Kernel& k) {
  AlignedBuffer buf(g.padded_size());
  FftPair fft(g, buf.data(), 1, Planner::estimate);
  std::vector<double> mu = sample_kernel(g, k);
  for (std::int64_t n = 0; n < g.padded_size(); ++n) buf[n] = mu[n];
  fft.forward();
  std::vector<double> sym(g.spectral_size());
  const fftw_complex* c = fft.spectrum();
  for (std::int64_t n = 0; n < g.spectral_size(); ++n) sym[n] = c[n][0] * g.cell_volume();
  return sym;
}

}  // namespace horizon::diffusion
