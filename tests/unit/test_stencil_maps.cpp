// StencilMaps: tensor stencils compacted losslessly (apply and flat() bit for bit the input maps), the rest kept.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <algorithm>
#include <random>
#include <vector>

#include "horizon/core/grid.hpp"
#include "horizon/engine/stencil_maps.hpp"

namespace {

using horizon::Grid;
using horizon::engine::quantize_fraction;
using horizon::engine::StencilMaps;

Grid grid(int dim, std::int64_t n) {
  Grid g;
  g.dim = dim;
  for (int a = 0; a < 3; ++a) {
    g.cells[a] = a < dim ? n : 1;
    g.lo[a] = 0;
    g.spacing[a] = 1.0 / double(n);
  }
  return g;
}

struct Maps {
  std::vector<std::int64_t> gamma, ptr{0}, idx;
  std::vector<double> w;
  std::size_t point = 0, unit = 0, scaled = 0, pair = 0, constant = 0, generic = 0;
};

// A multilinear (radix 2) or quadratic (radix 3) stencil written as the map builders write it.
void add_stencil(const Grid& g, Maps& m, std::int64_t gam, std::int64_t origin, int radix, const double* f,
                 double sigma) {
  const std::int64_t stride[3] = {1, g.padded_x(), g.padded_x() * g.cells[1]};
  double W[3][3];
  int n[3] = {1, 1, 1};
  std::int64_t off[3][3] = {};
  for (int a = 0; a < 3; ++a) W[a][0] = 1;
  for (int a = 0; a < g.dim; ++a) {
    if (f[a] == 0) continue;
    const double t = f[a];
    if (radix == 2) {
      n[a] = 2;
      W[a][0] = 1 - t;
      W[a][1] = t;
      off[a][1] = stride[a];
    } else {
      n[a] = 3;
      horizon::engine::lagrange3(t, W[a]);
      off[a][0] = -stride[a];
      off[a][2] = stride[a];
    }
  }
  m.gamma.push_back(gam);
  for (int i2 = 0; i2 < n[2]; ++i2)
    for (int i1 = 0; i1 < n[1]; ++i1)
      for (int i0 = 0; i0 < n[0]; ++i0) {
        double wt = 1;
        wt *= W[0][i0];
        if (g.dim > 1) wt *= W[1][i1];
        if (g.dim > 2) wt *= W[2][i2];
        m.idx.push_back(origin + off[0][i0] + off[1][i1] + off[2][i2]);
        m.w.push_back(sigma * wt);
      }
  m.ptr.push_back(std::int64_t(m.idx.size()));
}

// Random maps of every kind on a dim-D grid; the expected count of each kind. As in real maps, the nodes written
// (x index below N_x / 3, each once) are never read (stencils at x index N_x / 2 - 1 and beyond).
Maps random_maps(const Grid& g, unsigned seed, std::size_t nodes) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0, 1);
  std::uniform_int_distribution<int> kind(0, 6);
  Maps m;
  const std::int64_t nx = g.cells[0];
  std::vector<std::int64_t> targets;
  for (std::int64_t l = 0; l < g.cells[2]; ++l)
    for (std::int64_t j = 0; j < g.cells[1]; ++j)
      for (std::int64_t i = 0; i < nx / 3; ++i) targets.push_back(g.padded_index(i, j, l));
  std::shuffle(targets.begin(), targets.end(), rng);
  EXPECT_GE(targets.size(), nodes);
  std::uniform_int_distribution<std::int64_t> xi(nx / 2, nx - 3), yi(1, std::max<std::int64_t>(1, g.cells[1] - 3)),
      zi(1, std::max<std::int64_t>(1, g.cells[2] - 3));
  auto at = [&] { return g.padded_index(xi(rng), g.dim > 1 ? yi(rng) : 0, g.dim > 2 ? zi(rng) : 0); };
  for (std::size_t k = 0; k < nodes; ++k) {
    const std::int64_t gam = targets[k], origin = at();
    double f[3] = {0, 0, 0};
    const int kd = kind(rng);
    for (int a = 0; a < g.dim; ++a) {
      if (U(rng) < 0.35) continue;  // an inactive axis (a node line)
      f[a] = kd == 2 ? quantize_fraction(U(rng) - 0.5) : quantize_fraction(U(rng));
      if (f[a] == 0 || f[a] == 1 || f[a] == 0.5) f[a] = 0.25;  // t = +1/2 exactly does not fit the code
    }
    switch (kd) {
      case 0:  // plain mirror: sigma = -1 (Dirichlet) or +1 (Neumann)
      case 1:
        add_stencil(g, m, gam, origin, 2, f, kd == 0 ? -1.0 : 1.0);
        ++(f[0] == 0 && f[1] == 0 && f[2] == 0 ? m.point : m.unit);  // no active axis: one term of weight +-1
        break;
      case 2:  // third-order Neumann mirror
        add_stencil(g, m, gam, origin, 3, f, 1.0);
        ++(f[0] == 0 && f[1] == 0 && f[2] == 0 ? m.point : m.unit);
        break;
      case 3:  // boundary-value fallback: sigma = -(d / L)
        add_stencil(g, m, gam, origin, 2, f, -(0.3 + 0.6 * U(rng)));
        ++m.scaled;
        break;
      case 4:  // a volume constraint: no terms
        m.gamma.push_back(gam);
        m.ptr.push_back(std::int64_t(m.idx.size()));
        ++m.constant;
        break;
      case 6: {  // third-order Neumann rule near the boundary: c1 * (stencil at L1) + c2 * (stencil at L2)
        double t1[3], t2[3];
        for (int a = 0; a < 3; ++a) {
          t1[a] = f[a] == 0 ? 0 : f[a] - 0.5 == 0 ? 0.25 : f[a] - 0.5;  // in [-1/2, 1/2), multiples of 2^-32
          t2[a] = t1[a] == 0 ? 0 : quantize_fraction(0.5 * t1[a] - 0.1);
        }
        add_stencil(g, m, gam, origin, 3, t1, 1.7);
        add_stencil(g, m, gam, origin + 1, 3, t2, -0.7);
        m.gamma.pop_back();  // one node: join the two stencils' terms
        m.ptr.erase(m.ptr.end() - 2);
        ++m.pair;
        break;
      }
      default: {  // a least-squares fit: arbitrary terms
        m.gamma.push_back(gam);
        const int nt = 5 + int(U(rng) * 10);
        for (int q = 0; q < nt; ++q) {
          m.idx.push_back(at());
          m.w.push_back(U(rng) - 0.3);
        }
        m.ptr.push_back(std::int64_t(m.idx.size()));
        ++m.generic;
      }
    }
  }
  return m;
}

std::vector<double> field(const Grid& g) {
  std::vector<double> u(std::size_t(g.padded_size()));
  for (std::size_t n = 0; n < u.size(); ++n) u[n] = std::sin(0.731 * double(n)) + 0.01 * double(n % 13);
  return u;
}

// The flat maps applied as Constraints applied them before compaction.
template <class T>
void apply_flat(const Maps& m, const std::vector<double>& c, std::vector<T>& u) {
  for (std::size_t k = 0; k < m.gamma.size(); ++k) {
    double v = c[k];
    for (std::int64_t q = m.ptr[k]; q < m.ptr[k + 1]; ++q) v += m.w[std::size_t(q)] * double(u[std::size_t(m.idx[std::size_t(q)])]);
    u[std::size_t(m.gamma[k])] = T(v);
  }
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

}  // namespace

TEST(StencilMaps, CompactsEveryTensorStencilAndAppliesBitForBit) {
  for (int dim = 1; dim <= 3; ++dim) {
    const Grid g = grid(dim, dim == 1 ? 3000 : dim == 2 ? 60 : 24);
    const Maps m = random_maps(g, 17u + unsigned(dim), 600);
    StencilMaps s(g, m.gamma, m.ptr, m.idx, m.w);
    const auto cnt = s.counts();
    EXPECT_EQ(cnt.point, m.point) << dim;
    EXPECT_GT(cnt.point, 0u) << dim;
    EXPECT_EQ(cnt.unit, m.unit) << dim;
    EXPECT_EQ(cnt.scaled, m.scaled) << dim;
    EXPECT_EQ(cnt.pair, m.pair) << dim;
    EXPECT_EQ(cnt.constant, m.constant) << dim;
    EXPECT_EQ(cnt.generic, m.generic) << dim;
    ASSERT_EQ(s.order().size(), m.gamma.size());
    // Stored order: input order within each group, gamma permuted with it.
    for (std::size_t j = 0; j < m.gamma.size(); ++j) EXPECT_EQ(s.gamma()[j], m.gamma[s.order()[j]]);
    // flat() gives back the input terms of every node, in stored order, bit for bit.
    const StencilMaps::Flat f = s.flat();
    ASSERT_EQ(f.ptr.size(), m.gamma.size() + 1);
    for (std::size_t j = 0; j < m.gamma.size(); ++j) {
      const std::size_t k = s.order()[j];
      ASSERT_EQ(f.ptr[j + 1] - f.ptr[j], m.ptr[k + 1] - m.ptr[k]) << dim << " node " << j;
      for (std::int64_t q = 0; q < f.ptr[j + 1] - f.ptr[j]; ++q) {
        EXPECT_EQ(f.idx[std::size_t(f.ptr[j] + q)], m.idx[std::size_t(m.ptr[k] + q)]);
        const double a = f.w[std::size_t(f.ptr[j] + q)], b = m.w[std::size_t(m.ptr[k] + q)];
        EXPECT_EQ(std::memcmp(&a, &b, sizeof a), 0) << dim << " node " << j << " term " << q;
      }
    }
    // apply (with offsets, 1 and 2 threads, double and float) equals the flat maps applied.
    std::vector<double> c(m.gamma.size()), cs(m.gamma.size());
    for (std::size_t k = 0; k < c.size(); ++k) c[k] = 0.1 * double(k % 5) - 0.2;
    for (std::size_t j = 0; j < c.size(); ++j) cs[j] = c[s.order()[j]];
    for (int threads : {1, 2}) {
      std::vector<double> a = field(g), b = a;
      apply_flat(m, c, a);
      s.apply(cs.data(), b.data(), static_cast<double*>(nullptr), threads);
      EXPECT_TRUE(same_bits(a, b)) << dim;
      std::vector<float> af(a.size()), bf;
      const std::vector<double> u0 = field(g);
      for (std::size_t n = 0; n < af.size(); ++n) af[n] = float(u0[n]);
      bf = af;
      apply_flat(m, c, af);
      s.apply(cs.data(), bf.data(), static_cast<float*>(nullptr), threads);
      EXPECT_EQ(af, bf) << dim;
    }
    // read_nodes: every index read, sorted, once.
    std::vector<std::int64_t> r = m.idx;
    std::sort(r.begin(), r.end());
    r.erase(std::unique(r.begin(), r.end()), r.end());
    EXPECT_EQ(s.read_nodes(), r);
    // Bytes: 8 per node + 4 per point + (1 + dim) * 4 per stencil + 8 per scaled one + the pairs and generic terms.
    std::size_t gen_terms = 0;
    for (std::size_t j = 0; j < m.gamma.size(); ++j) {
      const std::size_t k = s.order()[j];
      if (j >= cnt.point + cnt.unit + cnt.scaled + cnt.pair + cnt.constant) gen_terms += std::size_t(m.ptr[k + 1] - m.ptr[k]);
    }
    const std::size_t expect = 8 * m.gamma.size() + 4 * cnt.point + 4 * std::size_t(1 + dim) * (cnt.unit + cnt.scaled) +
                               8 * cnt.scaled + (8 * std::size_t(1 + dim) + 16) * cnt.pair + 8 * (cnt.generic + 1) +
                               16 * gen_terms;
    EXPECT_EQ(s.bytes(), expect);
    EXPECT_EQ(StencilMaps::encoded_bytes(g, m.gamma, m.ptr, m.idx, m.w), expect);
  }
}

TEST(StencilMaps, KeepsWhatItCannotRebuildExactly) {
  const Grid g = grid(2, 30);
  const std::int64_t gam = g.padded_index(3, 3, 0), origin = g.padded_index(5, 6, 0);
  const double fq[3] = {quantize_fraction(0.3), quantize_fraction(0.71), 0};
  const double fr[3] = {0.3, 0.71, 0};  // not multiples of 2^-32
  Maps m;
  add_stencil(g, m, gam, origin, 2, fq, -1.0);   // compacts
  add_stencil(g, m, gam, origin, 2, fr, -1.0);   // generic: the fractions are not representable
  add_stencil(g, m, gam, origin, 2, fq, -1.0);
  m.w[m.w.size() - 2] = std::nextafter(m.w[m.w.size() - 2], 1.0);  // one weight off by an ulp: generic
  add_stencil(g, m, gam, origin, 2, fq, -1.0);
  std::swap(m.idx[m.idx.size() - 1], m.idx[m.idx.size() - 2]);  // terms out of the builders' order: generic
  add_stencil(g, m, gam, g.padded_index(25, 25, 0) + (std::int64_t(1) << 30), 2, fq, 1.0);  // base too far: generic
  StencilMaps s(g, m.gamma, m.ptr, m.idx, m.w);
  EXPECT_EQ(s.counts().unit, 1u);
  EXPECT_EQ(s.counts().generic, 4u);
  std::vector<double> c(m.gamma.size(), 0.0);
  const StencilMaps::Flat f = s.flat();
  EXPECT_EQ(f.idx.size(), m.idx.size());
  std::vector<double> wi = m.w, wo = f.w;
  std::sort(wi.begin(), wi.end());
  std::sort(wo.begin(), wo.end());
  EXPECT_TRUE(same_bits(wi, wo));
}

TEST(StencilMaps, QuantizedFractionsAreWithinHalfAStepOfTheInput) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> U(-0.5, 1.0);
  for (int i = 0; i < 10000; ++i) {
    const double f = U(rng), q = quantize_fraction(f);
    EXPECT_LE(std::abs(q - f), 0.5 / 4294967296.0 + 1e-17);
    EXPECT_EQ(q * 4294967296.0, std::nearbyint(q * 4294967296.0));
  }
}
