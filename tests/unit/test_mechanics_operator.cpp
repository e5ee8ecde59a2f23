// Unit tests of the mechanics operator: FFT = direct double sum, quadratic fields against the Navier operator, zero force
// under homogeneous strain, the energy identity E = sum W dV = -1/2 sum u.f dV, and the stability limit of Verlet.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "horizon/core/deck.hpp"
#include "horizon/engine/decomposition.hpp"
#include "horizon/mechanics/operator.hpp"
#include "horizon/mechanics/spec.hpp"

namespace {

using namespace horizon;
using namespace horizon::mechanics;

std::string deck(int dim, const std::string& model, double nu, const std::string& cells, double delta,
                 const std::string& extra = "") {
  const std::string lo = dim == 1 ? "[0]" : dim == 2 ? "[0, 0]" : "[0, 0, 0]";
  const std::string hi = dim == 1 ? "[1]" : dim == 2 ? "[1, 1]" : "[1, 1, 1]";
  char dl[64];
  std::snprintf(dl, sizeof dl, "%.17g", delta);
  std::string s = std::string("problem: mechanics\nhorizon: ") + dl + "\nmaterial: {model: " + model +
                  ", E: 2.0, rho: 1.0" + (model == "state_based" ? ", nu: " + std::to_string(nu) : std::string()) +
                  extra + "}\ndomain: {omega: {lo: " + lo + ", hi: " + hi + "}, periodic: true}\ndiscretization: {cells: " + cells + ", planner: estimate}\ntime: {t_final: 1}\n";
  return s;
}

MechanicsSpec spec_of(const std::string& text) {
  Deck d = Deck::from_string(text);
  return read_spec(d.root());
}

struct Fields3 {
  std::array<engine::AlignedBuffer, 3> a;
  explicit Fields3(std::int64_t n) {
    for (auto& x : a) x = engine::AlignedBuffer(n);
  }
  Fields f() { return {a[0].data(), a[1].data(), a[2].data()}; }
  ConstFields c() const { return {a[0].data(), a[1].data(), a[2].data()}; }
};

// Random u and (with `mask`) a random lambda; `dead`: lambda = 0 on every third row (j + l = 0 mod 3) as well, the rows
// the operator's passes skip (u stays random there).
void random_fill(const Grid& g, Fields3& u, engine::AlignedBuffer& lam, int dim, unsigned seed, bool mask, bool dead = false) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(-1, 1);
  for (std::int64_t l = 0; l < g.cells[2]; ++l)
    for (std::int64_t j = 0; j < g.cells[1]; ++j)
      for (std::int64_t i = 0; i < g.cells[0]; ++i) {
        const std::int64_t n = g.padded_index(i, j, l);
        for (int c = 0; c < dim; ++c) u.a[std::size_t(c)][n] = U(rng);
        lam[n] = mask ? (U(rng) > -0.6 ? 1.0 : 0.0) : 1.0;
        if (dead && (j + l) % 3 == 0) lam[n] = 0.0;
      }
}

double max_diff(const Grid& g, const Fields3& a, const Fields3& b, int dim, double* scale) {
  double e = 0, s = 0;
  for (std::int64_t l = 0; l < g.cells[2]; ++l)
    for (std::int64_t j = 0; j < g.cells[1]; ++j)
      for (std::int64_t i = 0; i < g.cells[0]; ++i) {
        const std::int64_t n = g.padded_index(i, j, l);
        for (int c = 0; c < dim; ++c) {
          e = std::max(e, std::abs(a.a[std::size_t(c)][n] - b.a[std::size_t(c)][n]));
          s = std::max(s, std::abs(b.a[std::size_t(c)][n]));
        }
      }
  *scale = s;
  return e;
}

void fft_equals_direct(int dim, const std::string& model, const std::string& cells, double delta, const std::string& extra = "",
                       bool dead = false, int threads = 1) {
  MechanicsSpec s = spec_of(deck(dim, model, 0.3, cells, delta, extra));
  auto dec = engine::make_serial_decomposition(s.grid);
  Operator op(s, *dec, threads);
  const Grid& g = s.grid;
  Fields3 u(g.padded_size()), f(g.padded_size()), fd(g.padded_size());
  engine::AlignedBuffer lam(g.padded_size());
  random_fill(g, u, lam, dim, 7u + unsigned(dim), true, dead);
  op.set_mask(lam.data());
  for (auto& a : f.a) std::fill(a.data(), a.data() + g.padded_size(), 1e300);  // every owned entry must be written
  op.force(u.c(), f.f());
  direct_force(s, g, lam.data(), u.c(), fd.f());
  double scale = 0;
  const double e = max_diff(g, f, fd, dim, &scale);
  EXPECT_LT(e, 1e-12 * scale) << model << " " << dim << "D: FFT - direct = " << e << " (scale " << scale << ")";
  std::printf("FFT = direct %s %dD: max|f_fft - f_direct| / max|f| = %.2e\n", model.c_str(), dim, e / scale);
}

}  // namespace

TEST(MechanicsOperator, FftEqualsDirect1D) { fft_equals_direct(1, "bond_based", "[40]", 0.1); }
TEST(MechanicsOperator, FftEqualsDirect2DBond) { fft_equals_direct(2, "bond_based", "[20, 16]", 0.16); }
TEST(MechanicsOperator, FftEqualsDirect2DState) { fft_equals_direct(2, "state_based", "[20, 16]", 0.16, ", plane: strain"); }
TEST(MechanicsOperator, FftEqualsDirect3DBond) { fft_equals_direct(3, "bond_based", "[12, 10, 8]", 0.26); }
TEST(MechanicsOperator, FftEqualsDirect3DState) { fft_equals_direct(3, "state_based", "[12, 10, 8]", 0.26); }
TEST(MechanicsOperator, FftEqualsDirectTrapezoid) { fft_equals_direct(2, "bond_based", "[20, 20]", 0.15, ", quadrature: trapezoid"); }
// Whole rows without a bonded node (a void half of a box, a z-layer cut-out) are skipped by the passes: the same f.
TEST(MechanicsOperator, FftEqualsDirectDeadRows) {
  fft_equals_direct(2, "state_based", "[20, 16]", 0.16, ", plane: strain", true, 2);
  fft_equals_direct(3, "bond_based", "[12, 10, 8]", 0.26, "", true, 2);
  fft_equals_direct(3, "state_based", "[12, 10, 8]", 0.26, "", true, 1);
}

// The row hook (the fused second kick of Verlet rides on it): called once per owned row, live or dead, on a thread
// below threads(), with f and W already final there (snapshots taken in the hook equal the fields after the call).
TEST(MechanicsOperator, RowHookSeesTheFinalForceOnEveryRowOnce) {
  for (const std::string model : {"bond_based", "state_based"}) {
    MechanicsSpec s = spec_of(deck(3, model, 0.3, "[12, 10, 8]", 0.26));
    auto dec = engine::make_serial_decomposition(s.grid);
    Operator op(s, *dec, 2);
    const Grid& g = s.grid;
    const std::int64_t np = g.padded_size(), px = g.padded_x(), rows = g.cells[1] * g.cells[2];
    Fields3 u(np), f(np), snap(np);
    engine::AlignedBuffer lam(np), W(np), Wsnap(np);
    random_fill(g, u, lam, 3, 11u, true, true);
    op.set_mask(lam.data());
    for (int with_w = 0; with_w < 2; ++with_w) {
      std::vector<int> calls(std::size_t(rows), 0);
      std::vector<int> bad_thread(1, 0);
      const RowHook hook = [&](int thread, std::int64_t b, std::int64_t e) {
        if (thread < 0 || thread >= op.threads()) bad_thread[0] = 1;
        ASSERT_EQ(e - b, g.cells[0]);
        ASSERT_EQ(b % px, 0);
        ++calls[std::size_t(b / px)];  // each row from one thread only
        for (int c = 0; c < 3; ++c) std::copy(f.a[std::size_t(c)].data() + b, f.a[std::size_t(c)].data() + e, snap.a[std::size_t(c)].data() + b);
        if (with_w) std::copy(W.data() + b, W.data() + e, Wsnap.data() + b);
      };
      if (with_w) op.force_and_energy(u.c(), f.f(), W.data(), &hook);
      else op.force(u.c(), f.f(), &hook);
      EXPECT_EQ(bad_thread[0], 0);
      for (std::int64_t r = 0; r < rows; ++r) EXPECT_EQ(calls[std::size_t(r)], 1) << model << " row " << r;
      double scale = 0;
      EXPECT_EQ(max_diff(g, snap, f, 3, &scale), 0.0) << model << " with_w " << with_w;
      if (with_w) {
        for (std::int64_t r = 0; r < rows; ++r)
          for (std::int64_t i = 0; i < g.cells[0]; ++i) EXPECT_EQ(Wsnap[r * px + i], W[r * px + i]);
      }
    }
  }
}

// f and W on the rows without a bonded node are zeroed once per mask and array, not on every call: after the
// preconditioner wrote into the same array, after another array, and after a new mask they are 0 again.
TEST(MechanicsOperator, DeadRowsOfTheForceStayZeroAcrossCalls) {
  MechanicsSpec s = spec_of(deck(3, "bond_based", 0.3, "[12, 10, 8]", 0.26));
  auto dec = engine::make_serial_decomposition(s.grid);
  Operator op(s, *dec, 2);
  const Grid& g = s.grid;
  const std::int64_t np = g.padded_size(), px = g.padded_x();
  Fields3 u(np), f(np), f2(np), fd(np);
  engine::AlignedBuffer lam(np);
  random_fill(g, u, lam, 3, 5u, true, true);
  op.set_mask(lam.data());
  direct_force(s, g, lam.data(), u.c(), fd.f());
  auto check = [&](Fields3& out, const char* what) {
    double scale = 0;
    const double e = max_diff(g, out, fd, 3, &scale);
    EXPECT_LT(e, 1e-12 * scale) << what;
    for (std::int64_t l = 0; l < g.cells[2]; ++l)
      for (std::int64_t j = 0; j < g.cells[1]; ++j)
        if ((j + l) % 3 == 0) {
          for (int c = 0; c < 3; ++c)
            for (std::int64_t i = 0; i < g.cells[0]; ++i) {
              ASSERT_EQ(out.a[std::size_t(c)][(l * g.cells[1] + j) * px + i], 0.0) << what;
            }
        }
  };
  for (auto& a : f.a) std::fill(a.data(), a.data() + np, 1e300);
  op.force(u.c(), f.f());
  check(f, "first call");
  op.force(u.c(), f.f());
  check(f, "second call");
  op.precondition(u.c(), f.f());  // writes every entry of f
  op.force(u.c(), f.f());
  check(f, "after precondition into the same array");
  for (auto& a : f2.a) std::fill(a.data(), a.data() + np, 1e300);
  op.force(u.c(), f2.f());
  check(f2, "another array");
  for (auto& a : f.a) std::fill(a.data(), a.data() + np, 1e300);
  op.set_mask(lam.data());
  op.force(u.c(), f.f());
  check(f, "after set_mask");
}

namespace {

// f on a quadratic field u_j = 1/2 H_jkl x_k x_l (lambda = 1 everywhere), at the box centre, against
// (a) the lattice tensor form (c/2) M_ijkl H_jkl + (lambda - mu) d_i div u (exact on the lattice) and
// (b) the Navier operator mu lap u + (lambda + mu) grad div u (the lattice's anisotropy error).
void quadratic(int dim, const std::string& model, double nu, double* lattice_err, double* navier_err, const std::string& extra = "") {
  const std::string cells = dim == 2 ? "[48, 48]" : "[28, 28, 28]";
  MechanicsSpec s = spec_of(deck(dim, model, nu, cells, dim == 2 ? 0.0833 : 0.108, extra));
  auto dec = engine::make_serial_decomposition(s.grid);
  Operator op(s, *dec, 1);
  const Grid& g = s.grid;
  Fields3 u(g.padded_size()), f(g.padded_size());
  engine::AlignedBuffer lam(g.padded_size());
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(-1, 1);
  double H[3][3][3] = {};
  for (int j = 0; j < dim; ++j)
    for (int k = 0; k < dim; ++k)
      for (int l = k; l < dim; ++l) H[j][k][l] = H[j][l][k] = U(rng);
  const double xc = 0.5;
  for (std::int64_t l = 0; l < g.cells[2]; ++l)
    for (std::int64_t j = 0; j < g.cells[1]; ++j)
      for (std::int64_t i = 0; i < g.cells[0]; ++i) {
        const std::int64_t n = g.padded_index(i, j, l);
        const double x[3] = {g.coord(0, i) - xc, dim > 1 ? g.coord(1, j) - xc : 0.0, dim > 2 ? g.coord(2, l) - xc : 0.0};
        lam[n] = 1.0;
        for (int c = 0; c < dim; ++c) {
          double v = 0;
          for (int k = 0; k < dim; ++k)
            for (int q = 0; q < dim; ++q) v += 0.5 * H[c][k][q] * x[k] * x[q];
          u.a[std::size_t(c)][n] = v;
        }
      }
  op.set_mask(lam.data());
  op.force(u.c(), f.f());
  // Lattice fourth moments M_ijkl = sum omega xi_i xi_j xi_k xi_l / |xi|^2 dV (omega = 1/|xi|).
  double M[3][3][3][3] = {};
  const int R = int(std::ceil(s.delta / g.spacing[0])) + 1;
  for (int c = (dim > 2 ? -R : 0); c <= (dim > 2 ? R : 0); ++c)
    for (int b = (dim > 1 ? -R : 0); b <= (dim > 1 ? R : 0); ++b)
      for (int a = -R; a <= R; ++a) {
        const double xi[3] = {a * g.spacing[0], dim > 1 ? b * g.spacing[1] : 0.0, dim > 2 ? c * g.spacing[2] : 0.0};
        const double r = std::sqrt(xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2]);
        if (r == 0 || r > s.delta * (1 + 1e-12)) continue;
        for (int i = 0; i < dim; ++i)
          for (int j = 0; j < dim; ++j)
            for (int k = 0; k < dim; ++k)
              for (int q = 0; q < dim; ++q) M[i][j][k][q] += xi[i] * xi[j] * xi[k] * xi[q] / (r * r * r) * g.cell_volume();
      }
  const std::int64_t ic = g.cells[0] / 2;
  const std::int64_t n = g.padded_index(ic, dim > 1 ? g.cells[1] / 2 : 0, dim > 2 ? g.cells[2] / 2 : 0);
  const double mu = s.material.mu, la = s.material.lambda;
  double el = 0, en = 0, scale = 0;
  for (int i = 0; i < dim; ++i) {
    double lat = 0, lap = 0, gd = 0;
    for (int j = 0; j < dim; ++j)
      for (int k = 0; k < dim; ++k)
        for (int q = 0; q < dim; ++q) lat += 0.5 * s.k.c * M[i][j][k][q] * H[j][k][q];
    for (int k = 0; k < dim; ++k) {
      lap += H[i][k][k];
      gd += H[k][k][i];
    }
    if (s.state_based()) lat += (la - mu) * gd;
    const double nav = mu * lap + (la + mu) * gd;
    el = std::max(el, std::abs(f.a[std::size_t(i)][n] - lat));
    en = std::max(en, std::abs(f.a[std::size_t(i)][n] - nav));
    scale = std::max(scale, std::abs(nav));
  }
  *lattice_err = el / scale;
  *navier_err = en / scale;
}

}  // namespace

TEST(MechanicsOperator, QuadraticFields) {
  struct Case {
    int dim;
    const char* model;
    double nu;
    const char* extra;
  };
  for (const Case& c : {Case{2, "bond_based", 0, ""}, Case{2, "state_based", 0.2, ", plane: strain"},
                        Case{2, "state_based", 0.3, ""}, Case{3, "bond_based", 0, ""}, Case{3, "state_based", 0.35, ""}}) {
    double el = 0, en = 0;
    quadratic(c.dim, c.model, c.nu, &el, &en, c.extra);
    EXPECT_LT(el, 1e-9) << c.model << " " << c.dim << "D: the lattice tensor form must hold to round-off";
    EXPECT_LT(en, 0.15) << c.model << " " << c.dim << "D: Navier within the lattice anisotropy (m = 3)";
    std::printf("quadratic %dD %s nu=%.2f: |f - lattice form|/|f| = %.2e, |f - Navier|/|f| = %.3e\n", c.dim, c.model,
                c.nu, el, en);
  }
}

TEST(MechanicsOperator, HomogeneousStrainGivesZeroBulkForce) {
  for (int dim : {2, 3}) {
    MechanicsSpec s = spec_of(deck(dim, "state_based", 0.3, dim == 2 ? "[40, 40]" : "[20, 20, 20]", dim == 2 ? 0.08 : 0.16));
    auto dec = engine::make_serial_decomposition(s.grid);
    Operator op(s, *dec, 1);
    const Grid& g = s.grid;
    Fields3 u(g.padded_size()), f(g.padded_size());
    engine::AlignedBuffer lam(g.padded_size());
    for (std::int64_t l = 0; l < g.cells[2]; ++l)
      for (std::int64_t j = 0; j < g.cells[1]; ++j)
        for (std::int64_t i = 0; i < g.cells[0]; ++i) {
          const std::int64_t n = g.padded_index(i, j, l);
          lam[n] = 1;
          const double x = g.coord(0, i) - 0.5, y = g.coord(1, j) - 0.5, z = dim > 2 ? g.coord(2, l) - 0.5 : 0.0;
          u.a[0][n] = 0.3 * x + 0.1 * y - 0.2 * z;
          u.a[1][n] = -0.4 * x + 0.2 * y + 0.5 * z;
          if (dim > 2) u.a[2][n] = 0.7 * x - 0.1 * y + 0.3 * z;
        }
    op.set_mask(lam.data());
    op.force(u.c(), f.f());
    const std::int64_t n = g.padded_index(g.cells[0] / 2, g.cells[1] / 2, dim > 2 ? g.cells[2] / 2 : 0);
    for (int c = 0; c < dim; ++c) EXPECT_LT(std::abs(f.a[std::size_t(c)][n]), 1e-9 * s.k.beta * 0.1) << dim << "D comp " << c;
  }
}

TEST(MechanicsOperator, EnergyIdentityWithMask) {
  for (int dim : {2, 3})
  for (bool dead : {false, true})
  for (const char* model : {"bond_based", "state_based"}) {
    SCOPED_TRACE(testing::Message() << dim << "D " << model << (dead ? " with dead rows" : ""));
    MechanicsSpec s = spec_of(deck(dim, model, 0.3, dim == 3 ? "[12, 12, 10]" : "[24, 20]", 0.2,
                                    dim == 2 && std::string(model) == "state_based" ? ", plane: strain" : ""));
    auto dec = engine::make_serial_decomposition(s.grid);
    Operator op(s, *dec, dead ? 2 : 1);
    const Grid& g = s.grid;
    Fields3 u(g.padded_size()), f(g.padded_size()), f2(g.padded_size());
    engine::AlignedBuffer lam(g.padded_size()), W(g.padded_size());
    random_fill(g, u, lam, dim, 11u, true, dead);
    op.set_mask(lam.data());
    op.force(u.c(), f.f());
    op.force_and_energy(u.c(), f2.f(), W.data());
    double ew = 0, ef = 0, df = 0, sf = 0;
    for (std::int64_t l = 0; l < g.cells[2]; ++l)
      for (std::int64_t j = 0; j < g.cells[1]; ++j)
        for (std::int64_t i = 0; i < g.cells[0]; ++i) {
          const std::int64_t n = g.padded_index(i, j, l);
          ew += W[n];
          if (lam[n] == 0.0) {
            EXPECT_EQ(W[n], 0.0);
          }
          for (int c = 0; c < dim; ++c) {
            ef -= 0.5 * u.a[std::size_t(c)][n] * f.a[std::size_t(c)][n];
            df = std::max(df, std::abs(f.a[std::size_t(c)][n] - f2.a[std::size_t(c)][n]));
            sf = std::max(sf, std::abs(f.a[std::size_t(c)][n]));
          }
        }
    EXPECT_LT(std::abs(ew - ef), 1e-11 * std::abs(ef)) << model;
    EXPECT_LT(df, 1e-12 * sf) << model << ": force() and force_and_energy() differ";
  }
}

TEST(MechanicsOperator, ContinuumConstantsMatchThePapers) {
  // Bond-based micromoduli: 3D 12E/(pi delta^4), 2D plane stress 9E/(pi delta^3), plane strain 48E/(5 pi delta^3),
  // 1D 2E/delta^2 (the bar's kappa).
  const double pi = 3.141592653589793, d3 = 0.26, d2 = 0.16, d1 = 0.1;
  EXPECT_NEAR(spec_of(deck(3, "bond_based", 0, "[12, 10, 8]", d3, ", normalize: continuum")).k.c,
              12 * 2.0 / (pi * std::pow(d3, 4)), 1e-9 * 12 * 2.0 / (pi * std::pow(d3, 4)));
  EXPECT_NEAR(spec_of(deck(2, "bond_based", 0, "[20, 16]", d2, ", normalize: continuum")).k.c, 9 * 2.0 / (pi * std::pow(d2, 3)),
              1e-9 * 9 * 2.0 / (pi * std::pow(d2, 3)));
  EXPECT_NEAR(spec_of(deck(2, "bond_based", 0, "[20, 16]", d2, ", normalize: continuum, plane: strain")).k.c,
              48 * 2.0 / (5 * pi * std::pow(d2, 3)), 1e-9 * 48 * 2.0 / (5 * pi * std::pow(d2, 3)));
  EXPECT_NEAR(spec_of(deck(1, "bond_based", 0, "[40]", d1, ", normalize: continuum")).k.c, 2 * 2.0 / (d1 * d1), 1e-9);
}

// precision: float (the FFT path in fftwf, double accumulation, double u/f/W): the same f and W as double to float
// round-off relative to their maxima, 2D and 3D, both models, with a mask and dead rows; and really in float (the
// difference is not double round-off).
TEST(MechanicsOperator, FloatMatchesDouble) {
  for (int dim : {2, 3})
    for (const char* model : {"bond_based", "state_based"}) {
      SCOPED_TRACE(testing::Message() << dim << "D " << model);
      MechanicsSpec s = spec_of(deck(dim, model, 0.3, dim == 3 ? "[12, 12, 10]" : "[24, 20]", 0.2,
                                     dim == 2 && std::string(model) == "state_based" ? ", plane: strain" : ""));
      MechanicsSpec sf = s;
      sf.precision = engine::Precision::f32;
      auto dec = engine::make_serial_decomposition(s.grid);
      Operator op(s, *dec, 1), opf(sf, *dec, 2);
      EXPECT_EQ(opf.precision(), engine::Precision::f32);
      const Grid& g = s.grid;
      Fields3 u(g.padded_size()), f(g.padded_size()), ff(g.padded_size());
      engine::AlignedBuffer lam(g.padded_size()), W(g.padded_size()), Wf(g.padded_size());
      random_fill(g, u, lam, dim, 5u, true, true);
      op.set_mask(lam.data());
      opf.set_mask(lam.data());
      op.force_and_energy(u.c(), f.f(), W.data());
      opf.force_and_energy(u.c(), ff.f(), Wf.data());
      double scale = 0;
      const double ef = max_diff(g, ff, f, dim, &scale) / scale;
      double ew = 0, sw = 0;
      for (std::int64_t n = 0; n < g.padded_size(); ++n) {
        if (n % g.padded_x() >= g.cells[0]) continue;  // row padding
        ew = std::max(ew, std::abs(Wf[n] - W[n]));
        sw = std::max(sw, std::abs(W[n]));
      }
      ew /= sw;
      EXPECT_LT(ef, 1e-6);  // 2^-24 = 6e-8 per rounding; measured 1.0-1.5e-7
      EXPECT_LT(ew, 1e-6);
      EXPECT_GT(ef, 1e-10) << "the float operator computed in double";
      std::printf("float vs double %s %dD: max|df|/max|f| = %.2e, max|dW|/max|W| = %.2e\n", model, dim, ef, ew);
    }
}
