// Sparse assembly of the bar systems of Figs. 3, 4, 6 and 7 and their direct solution.
#include "horizon/bar/bar_solver.hpp"

#include <Eigen/Core>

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

/// The system in LAPACK band storage, filled row by row: node k (possibly a ghost, -m <= k <= n+m)
/// is column k + offset.
struct Assembler {
  Assembler(int rows_, int offset_, int band) : offset(offset_), rows(rows_), kl(band), ku(band) {
    ldab = 2 * kl + ku + 1;
    ab.assign(static_cast<std::size_t>(ldab) * rows, 0.0);
    rhs = Eigen::VectorXd::Zero(rows);
  }
  void add(int row, int node, double v) {
    int col = node + offset;
    // A(row, col) -> AB(kl + ku + row - col, col), 0-based, column-major.
    ab[static_cast<std::size_t>(col) * ldab + kl + ku + row - col] += v;
  }
  int offset, rows, kl, ku, ldab;
  std::vector<double> ab;
  Eigen::VectorXd rhs;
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

// LAPACK's banded LU with partial pivoting (Debian liblapack).
extern "C" void dgbsv_(const int* n, const int* kl, const int* ku, const int* nrhs, double* ab, const int* ldab,
                       int* ipiv, double* b, const int* ldb, int* info);

/// Solves the assembled banded system with dgbsv: O(N kl ku) work (n = 10^6 in a fraction of a second).
Eigen::VectorXd solve_banded(Assembler& a) {
  std::vector<int> ipiv(a.rows);
  Eigen::VectorXd u = a.rhs;
  const int nrhs = 1;
  int info = 0;
  dgbsv_(&a.rows, &a.kl, &a.ku, &nrhs, a.ab.data(), &a.ldab, ipiv.data(), u.data(), &a.rows, &info);
  if (info != 0)
    throw std::runtime_error(info > 0 ? "the bar system is singular (LAPACK dgbsv: zero pivot)"
                                      : "LAPACK dgbsv rejected its arguments");
  return u;
}

}  // namespace

namespace {
Assembler assemble(const BarSpec& s) {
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

  // Bandwidth: the stencil reaches m nodes (2m across a ghost row of the full system); the
  // Neumann rows reach 2.
  const int reach = s.method == Method::llem ? 1 : s.m;
  Assembler a(n + 1 + 2 * ghosts, ghosts, std::max(2, full ? 2 * reach : reach));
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

  return a;
}
}  // namespace

BarSolution solve_bar(const BarSpec& s) {
  Assembler a = assemble(s);
  const int n = s.n, ghosts = a.offset;
  const double h = s.length / n;
  auto row_of = [&](int node) { return node + ghosts; };
  Eigen::VectorXd u = solve_banded(a);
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


DenseSystem assemble_dense(const BarSpec& s) {
  Assembler a = assemble(s);
  DenseSystem d;
  d.offset = a.offset;
  d.A = Eigen::MatrixXd::Zero(a.rows, a.rows);
  for (int col = 0; col < a.rows; ++col)
    for (int row = std::max(0, col - a.ku); row <= std::min(a.rows - 1, col + a.kl); ++row)
      d.A(row, col) = a.ab[static_cast<std::size_t>(col) * a.ldab + a.kl + a.ku + row - col];
  d.b = a.rhs;
  return d;
}

}  // namespace horizon::bar
