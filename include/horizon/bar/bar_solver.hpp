// Assembly and direct solve of the 1D static bar for LLEM, EDM (full and reduced), EDM I/II and VHM.
#pragma once
#include <Eigen/Core>

#include <functional>
#include <string>
#include <vector>

namespace horizon::bar {

enum class Method { llem, edm, edm1, edm2, vhm };
enum class EndType { dirichlet, neumann };

/// Parses "llem" | "edm" | "edm1" | "edm2" | "vhm"; throws std::invalid_argument otherwise.
Method parse_method(const std::string& name);
std::string method_name(Method m);

/// Boundary condition at one end: Dirichlet u = value, or Neumann EA u' = value (u' = du/dx, not the
/// outward normal derivative, at both ends: eqs. 3, 24, 40).
struct End {
  EndType type = EndType::dirichlet;
  double value = 0.0;
};

/// One discrete bar problem on x_i = i h, i = 0..n, h = length / n, delta = m h.
struct BarSpec {
  Method method = Method::vhm;
  double length = 1.0;  ///< bar length [m]
  double EA = 1.0;      ///< axial stiffness [N]
  int n = 32;           ///< number of intervals
  int m = 2;            ///< delta / h (>= 1); ignored by LLEM
  End left, right;
  /// Body force density f_b(x_i) [N/m] for node i = 1..n-1 (called as load(i, x_i)).
  std::function<double(int i, double x)> load;
  /// EDM only: solve the full extended system with odd-extension ghost rows (Fig. 3) instead of the
  /// reduced system (Fig. 4). Both give the same u_0..u_n.
  bool full_system = false;
};

struct BarSolution {
  std::vector<double> x;  ///< node coordinates, size n + 1
  std::vector<double> u;  ///< displacements u_0..u_n [m]
  int unknowns = 0;       ///< size of the linear system solved
};

/// Assembles and solves the bar system with a sparse LU factorisation. Throws std::invalid_argument
/// for inconsistent specs (n < 2, n < m, Neumann at both ends) and std::runtime_error when the
/// factorisation fails.
///
/// Rows (all methods): Dirichlet rows scaled by EA/h^2 like the interior rows; Neumann rows use the
/// second-order one-sided difference EA (3u_n - 4u_{n-1} + u_{n-2}) / (2h) = g (Fig. 4, 6, 7), or at the
/// left end EA (-3u_0 + 4u_1 - u_2) / (2h) = g. Interior rows i = 1..n-1:
///   LLEM: EA (2u_i - u_{i-1} - u_{i+1}) / h^2 = f_b(x_i)                                   (Fig. 7)
///   EDM:  kappa sum_j c_j (2u_i - u_{i+j} - u_{i-j}) = f_b(x_i), ghosts u_{-k} = 2u_0 - u_k,
///         u_{n+k} = 2u_n - u_{n-k}                                          (eqs. 20-22, 26-31)
///   EDM I / II: EDM with rows i < m from an end multiplied by the factor of eqs. 18-19 / the
///         numerical factor (8/7 for m = 2, eq. 35)
///   VHM:  the EDM stencil with the local horizon min(i, n-i, m) h and kappa_bar delta_v^2 = kappa delta^2
///         (eqs. 37, 41; Fig. 6)
BarSolution solve_bar(const BarSpec& spec);

/// The system solve_bar() solves, as a dense matrix (tests, small n). Column/row k + offset holds node k
/// (offset = m for the full EDM system, whose first and last m unknowns are the ghosts, else 0).
struct DenseSystem {
  Eigen::MatrixXd A;
  Eigen::VectorXd b;
  int offset = 0;
};
DenseSystem assemble_dense(const BarSpec& spec);

}  // namespace horizon::bar
