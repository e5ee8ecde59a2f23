// Sparse assembly of the bar systems of Figs. 3, 4, 6 and 7 and their direct solution.
#include "horizon/bar/bar_solver.hpp"

#include <Eigen/Sparse>
#include <Eigen/SparseLU>

#include <algorithm>
#include <stdexcept>

#include "horizon/bar/stencil.hpp"

namespace horizon::bar {

Method parse_method(const std::string& name) {
  if (name == "llem") return Method::llem;
  if (name == "edm") return Method::edm;
  if (name == "edm1") return Method::edm1;
  if (name == "edm2") return Method::edm2;
  if (name == "vhm") return Method::vhm;
  throw std::invalid_argument("unknown bar method '" + name + "'");
}

std::string method_name(Method m) {
  switch (m) {
    case Method::llem: return "llem";
    case Method::edm: return "edm";
    case Method::edm1: return "edm1";
    case Method::edm2: return "edm2";
    case Method::vhm: return "vhm";
  }
  return "?";
}

namespace {

using Triplets = std::vector<Eigen::Triplet<double>>;

/// Maps node index k (possibly a ghost, -m <= k <= n+m) to a column, and collects row entries.
struct Assembler {
  int offset = 0;  // column of node k is k + offset
  int rows = 0;
  Triplets t;
  Eigen::VectorXd rhs;
  void add(int row, int node, double v) { t.emplace_back(row, node + offset, v); }
};

/// Neumann row at the right (sign +1) or left (sign -1) end: EA u'(end) = g, one-sided, second order.
void neumann_row(Assembler& a, int row, int end_node, int inward, double EA, double h, double g) {
  double s = EA / (2.0 * h) * (inward < 0 ? 1.0 : -1.0);
  a.add(row, end_node, 3.0 * s);
  a.add(row, end_node + inward, -4.0 * s);
  a.add(row, end_node + 2 * inward, 1.0 * s);
  a.rhs[row] = g;
}

void dirichlet_row(Assembler& a, int row, int node, double scale, double value) {
  a.add(row, node, scale);
  a.rhs[row] = scale * value;
}

double edm_row_factor(const BarSpec& s, int i) {
  int d = std::min(i, s.n - i);  // nodes to the nearer end
  if (d >= s.m) return 1.0;
  if (s.method == Method::edm1) return edm_analytical_factor(double(d) / s.m);
  if (s.method == Method::edm2) return edm_numerical_factor(s.m, d);
  return 1.0;
}

}  // namespace

BarSolution solve_bar(const BarSpec& s) {
  if (s.n < 2) throw std::invalid_argument("the bar needs n >= 2 intervals");
  if (s.m < 1) throw std::invalid_argument("m = delta/h must be >= 1");
  if (s.method != Method::llem && s.m > s.n)
    throw std::invalid_argument("the horizon is longer than the bar (m > n)");
  if (s.left.type == EndType::neumann && s.right.type == EndType::neumann)
    throw std::invalid_argument("Neumann conditions at both ends leave the bar singular (rigid motion)");
  if (!s.load) throw std::invalid_argument("no load function");
  if (!(s.length > 0) || !(s.EA > 0)) throw std::invalid_argument("length and EA must be positive");

  const int n = s.n;
  const double h = s.length / n;
  const double EA = s.EA;
  const double row_scale = EA / (h * h);
  const bool edm = s.method == Method::edm || s.method == Method::edm1 || s.method == Method::edm2;
  const bool full = edm && s.full_system;
  const int ghosts = full ? s.m : 0;

  Assembler a;
  a.offset = ghosts;
  a.rows = n + 1 + 2 * ghosts;
  a.rhs = Eigen::VectorXd::Zero(a.rows);
  auto row_of = [&](int node) { return node + ghosts; };

  // Interior rows i = 1..n-1.
  std::vector<double> c_global = pd_coefficients(s.method == Method::llem ? 1 : s.m);
  for (int i = 1; i < n; ++i) {
    int mi = s.m;
    const std::vector<double>* c = &c_global;
    std::vector<double> c_local;
    if (s.method == Method::llem) {
      mi = 1;
    } else if (s.method == Method::vhm) {
      mi = std::min({i, n - i, s.m});
      if (mi != s.m) {
        c_local = pd_coefficients(mi);
        c = &c_local;
      }
    }
    // kappa = 2 EA / delta_i^2 with delta_i = mi h (eq. 9, eq. 41 for VHM).
    double kappa = 2.0 * EA / (double(mi) * mi * h * h);
    if (edm) kappa *= edm_row_factor(s, i);
    int row = row_of(i);
    for (int j = 1; j <= mi; ++j) {
      double w = kappa * (*c)[j - 1];
      a.add(row, i, 2.0 * w);
      for (int k : {i + j, i - j}) {
        if (k >= 0 && k <= n) {
          a.add(row, k, -w);
        } else if (full) {
          a.add(row, k, -w);  // ghost unknown, tied by its odd-extension row
        } else if (k < 0) {   // reduced system: u_k = 2 u_0 - u_{-k}
          a.add(row, 0, -2.0 * w);
          a.add(row, -k, w);
        } else {              // u_k = 2 u_n - u_{2n-k}
          a.add(row, n, -2.0 * w);
          a.add(row, 2 * n - k, w);
        }
      }
    }
    a.rhs[row] = s.load(i, i * h);
  }

  // Boundary rows. The full EDM system with m >= 2 uses the centred Neumann form of Fig. 3,
  // EA [u_{n-2} - 4u_{n-1} + 4u_{n+1} - u_{n+2}] / (4h) = g, which the odd extension turns into the
  // one-sided form of the reduced system (Fig. 4).
  auto boundary = [&](const End& end, int node, int inward) {
    if (end.type == EndType::dirichlet) {
      dirichlet_row(a, row_of(node), node, row_scale, end.value);
    } else if (full && s.m >= 2) {
      double q = EA / (4.0 * h) * (inward < 0 ? 1.0 : -1.0);
      int r = row_of(node);
      a.add(r, node + 2 * inward, q), a.add(r, node + inward, -4.0 * q);
      a.add(r, node - inward, 4.0 * q), a.add(r, node - 2 * inward, -q);
      a.rhs[r] = end.value;
    } else {
      neumann_row(a, row_of(node), node, inward, EA, h, end.value);
    }
  };
  boundary(s.left, 0, +1);
  boundary(s.right, n, -1);

  // Odd-extension rows of the full EDM system (eqs. 28-31), scaled like the interior rows.
  for (int k = 1; k <= ghosts; ++k) {
    int rl = row_of(-k);
    a.add(rl, -k, row_scale), a.add(rl, 0, -2.0 * row_scale), a.add(rl, k, row_scale);
    int rr = row_of(n + k);
    a.add(rr, n + k, row_scale), a.add(rr, n, -2.0 * row_scale), a.add(rr, n - k, row_scale);
  }

  Eigen::SparseMatrix<double> A(a.rows, a.rows);
  A.setFromTriplets(a.t.begin(), a.t.end());
  A.makeCompressed();
  Eigen::SparseLU<Eigen::SparseMatrix<double>, Eigen::COLAMDOrdering<int>> lu;
  lu.compute(A);
  if (lu.info() != Eigen::Success) throw std::runtime_error("sparse LU factorisation failed: " + lu.lastErrorMessage());
  Eigen::VectorXd u = lu.solve(a.rhs);
  if (lu.info() != Eigen::Success) throw std::runtime_error("sparse LU solve failed");

  BarSolution sol;
  sol.unknowns = a.rows;
  sol.x.resize(n + 1);
  sol.u.resize(n + 1);
  for (int i = 0; i <= n; ++i) {
    sol.x[i] = i * h;
    sol.u[i] = u[row_of(i)];
  }
  return sol;
}

}  // namespace horizon::bar
