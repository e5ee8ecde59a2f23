// Peridynamic bar stencil weights and the EDM correction factors.
#include "horizon/bar/stencil.hpp"

#include <cmath>
#include <stdexcept>

namespace horizon::bar {

std::vector<double> pd_coefficients(int m) {
  if (m < 1) throw std::invalid_argument("pd_coefficients: m must be >= 1");
  std::vector<double> c(static_cast<std::size_t>(m));
  for (int j = 1; j <= m; ++j) c[j - 1] = (j < m ? 1.0 : 0.5) / j;
  return c;
}

double edm_analytical_factor(double s) {
  if (!(s > 0.0) || s > 1.0) throw std::invalid_argument("edm_analytical_factor: s must be in (0, 1]");
  return 1.0 / (4.0 * s - (3.0 - 2.0 * std::log(s)) * s * s);
}

double edm_numerical_factor(int m, int i) {
  if (i >= m) return 1.0;
  if (i < 1) throw std::invalid_argument("edm_numerical_factor: i must be >= 1");
  auto c = pd_coefficients(m);
  double sum = 0.0;
  for (int j = i + 1; j <= m; ++j) sum += c[j - 1] * double(j - i) * double(j - i);
  return 1.0 / (1.0 - 2.0 / (double(m) * m) * sum);
}

}  // namespace horizon::bar
