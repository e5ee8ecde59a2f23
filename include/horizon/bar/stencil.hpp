// Discrete peridynamic stencils for the 1D bar (Prudhomme & Diehl 2020, Sections 3-5) for any m = delta/h.
#pragma once
#include <vector>

namespace horizon::bar {

/// Trapezoidal-rule weights of the 1D bond-based operator, eq. (26) generalised to m = delta/h:
///   -L u_i = kappa * sum_{j=1..m} c_j (2 u_i - u_{i+j} - u_{i-j}),  kappa = 2 EA / delta^2  (eq. 9),
/// with c_j = w_j / j, trapezoid weights w_j = 1 (j < m), 1/2 (j = m). Returns c_1..c_m (index 0 = c_1).
/// For m = 2 this is eq. (26)/(27); for m = 1 it is the local 3-point stencil of Fig. 7.
std::vector<double> pd_coefficients(int m);

/// Analytical EDM correction factor kappa_bar / kappa of eqs. (18)-(19) at s = distance-to-end / delta,
/// 0 < s <= 1: 1 / (4 s - (3 - 2 ln s) s^2). Equals 1 at s = 1; 1.1068970192... at s = 1/2.
double edm_analytical_factor(double s);

/// Numerical EDM correction factor (EDM II) for the row i = 1..m-1 nodes from an end: the factor that
/// makes the reduced odd-extension row exact for quadratics,
///   1 / (1 - (2/m^2) sum_{j=i+1..m} c_j (j - i)^2),
/// which is 8/7 for m = 2, i = 1 (eq. 35). Returns 1 for i >= m.
double edm_numerical_factor(int m, int i);

}  // namespace horizon::bar
