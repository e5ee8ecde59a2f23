// Node classification into Omega, Gamma (layer of thickness delta, by FFT dilation) and the gap Lambda.
#include "horizon/engine/domain.hpp"

#include <cmath>

#include "horizon/core/deck.hpp"
#include "horizon/engine/fft.hpp"

namespace horizon::engine {
namespace {

// Minimum-image displacement of node index i from node 0 along axis a.
double offset(const Grid& g, int a, std::int64_t i) {
  const std::int64_t n = g.cells[a];
  return double(i <= n / 2 ? i : i - n) * g.spacing[a];
}

// The ball |xi| <= delta (1 + 1e-12) sampled at the periodic displacement of every node from node 0 (padded layout):
// the nodes a horizon reaches, with the tolerance the kernels use, so that Gamma is exactly their support.
void sample_ball(const Grid& g, double delta, double* b) {
  const std::int64_t px = g.padded_x();
  for (std::int64_t l = 0; l < g.cells[2]; ++l) {
    const double z = g.dim > 2 ? offset(g, 2, l) : 0.0;
    for (std::int64_t j = 0; j < g.cells[1]; ++j) {
      const double y = g.dim > 1 ? offset(g, 1, j) : 0.0;
      const std::int64_t row = g.padded_index(0, j, l);
      for (std::int64_t i = 0; i < g.cells[0]; ++i) {
        const double x = offset(g, 0, i);
        b[row + i] = std::sqrt(x * x + y * y + z * z) > delta * (1 + 1e-12) ? 0.0 : 1.0;
      }
      for (std::int64_t i = g.cells[0]; i < px; ++i) b[row + i] = 0.0;
    }
  }
}

}  // namespace

bool Shape::contains(const std::array<double, 3>& p, int dim) const {
  switch (type) {
    case Type::box:
      for (int a = 0; a < dim; ++a)
        if (!(p[a] > lo[a] && p[a] < hi[a])) return false;
      return true;
    case Type::sphere: {
      double r2 = 0;
      for (int a = 0; a < dim; ++a) r2 += (p[a] - center[a]) * (p[a] - center[a]);
      return r2 < radius * radius;
    }
    case Type::cylinder: {
      double r2 = 0;
      for (int a = 0; a < dim; ++a)
        if (a != axis) r2 += (p[a] - center[a]) * (p[a] - center[a]);
      return r2 < radius * radius && std::abs(p[axis] - center[axis]) < half_length;
    }
  }
  return false;
}

std::array<double, 3> node_point(const Grid& g, std::int64_t i, std::int64_t j, std::int64_t l) {
  return {g.coord(0, i), g.dim > 1 ? g.coord(1, j) : 0.0, g.dim > 2 ? g.coord(2, l) : 0.0};
}

bool in_omega(const Grid& g, const DomainSpec& s, const std::array<double, 3>& p) {
  for (int a = 0; a < g.dim; ++a) {
    double tol = 1e-9 * g.spacing[a];
    if (p[a] < s.omega_lo[a] - tol || p[a] > s.omega_hi[a] + tol) return false;
  }
  for (const auto& c : s.cutouts)
    if (c.contains(p, g.dim)) return false;
  return true;
}

bool omega_holds_a_node(const Grid& g, const DomainSpec& s) {
  auto any = [&](std::int64_t k) {
    for (std::int64_t l = 0; l < g.cells[2]; l += k)
      for (std::int64_t j = 0; j < g.cells[1]; j += k)
        for (std::int64_t i = 0; i < g.cells[0]; i += k)
          if (in_omega(g, s, node_point(g, i, j, l))) return true;
    return false;
  };
  // A coarse pass first (at most ~2^22 nodes): a large grid with a large cutout finds Omega there at once.
  const double n = double(g.nodes()), cap = double(1 << 22);
  const std::int64_t k = n > cap ? std::int64_t(std::ceil(std::pow(n / cap, 1.0 / g.dim))) : 1;
  return (k > 1 && any(k)) || any(1);
}

void require_omega_nodes(const DeckNode& root, const Grid& g, const DomainSpec& s, const std::string& remedy) {
  if (omega_holds_a_node(g, s)) return;
  const DeckNode dom = root.child("domain");
  if (!s.cutouts.empty()) dom.fail_at("cutouts", "the cutouts cover every node of Omega: nothing is left to solve for");
  dom.fail_at("omega", "the Omega box holds no node of the grid (" + remedy + ")");
}

std::vector<double> omega_mask(const Domain& d) {
  std::vector<double> chi(d.kind.size(), 0.0);
  for (std::int64_t n : d.omega) chi[std::size_t(n)] = 1.0;
  return chi;
}

Domain build_domain(const Grid& g, const DomainSpec& s, double delta, int threads) {
  std::vector<NodeKind> kind(std::size_t(g.padded_size()), NodeKind::gap);
  for (std::int64_t l = 0; l < g.cells[2]; ++l)
    for (std::int64_t j = 0; j < g.cells[1]; ++j)
      for (std::int64_t i = 0; i < g.cells[0]; ++i)
        if (in_omega(g, s, node_point(g, i, j, l))) kind[std::size_t(g.padded_index(i, j, l))] = NodeKind::omega;
  return complete_domain(g, std::move(kind), delta, s.gamma_complement, threads);
}

Domain complete_domain(const Grid& g, std::vector<NodeKind> kind, double delta, bool gamma_complement, int threads) {
  Domain d;
  d.kind = std::move(kind);
  if (gamma_complement) {
    for (std::int64_t l = 0; l < g.cells[2]; ++l)
      for (std::int64_t j = 0; j < g.cells[1]; ++j)
        for (std::int64_t i = 0; i < g.cells[0]; ++i) {
          auto n = std::size_t(g.padded_index(i, j, l));
          if (d.kind[n] != NodeKind::omega) d.kind[n] = NodeKind::gamma;
        }
  } else {
    // Dilation: count of Omega nodes within delta = (ball * chi), by FFT; Gamma where the count is >= 1.
    AlignedBuffer ball(g.padded_size()), mask(g.padded_size());
    FftPair fb(g, ball.data(), threads, Planner::estimate), fm(g, mask.data(), threads, Planner::estimate);
    sample_ball(g, delta, ball.data());
    for (std::int64_t n = 0; n < g.padded_size(); ++n) mask[n] = d.kind[std::size_t(n)] == NodeKind::omega ? 1.0 : 0.0;
    fb.forward();
    fm.forward();
    for (std::int64_t k = 0; k < g.spectral_size(); ++k) {
      double re = fb.spectrum()[k][0], im = fb.spectrum()[k][1];
      double mr = fm.spectrum()[k][0], mi = fm.spectrum()[k][1];
      fm.spectrum()[k][0] = (re * mr - im * mi) / double(g.nodes());
      fm.spectrum()[k][1] = (re * mi + im * mr) / double(g.nodes());
    }
    fm.backward();
    for (std::int64_t l = 0; l < g.cells[2]; ++l)
      for (std::int64_t j = 0; j < g.cells[1]; ++j)
        for (std::int64_t i = 0; i < g.cells[0]; ++i) {
          auto n = std::size_t(g.padded_index(i, j, l));
          if (d.kind[n] != NodeKind::omega && mask[std::int64_t(n)] > 0.5) d.kind[n] = NodeKind::gamma;
        }
  }
  std::array<std::size_t, 3> count{0, 0, 0};  // exact sizes first: push_back's doubling would waste up to 8 B/node
  for (std::int64_t l = 0; l < g.cells[2]; ++l)
    for (std::int64_t j = 0; j < g.cells[1]; ++j)
      for (std::int64_t i = 0; i < g.cells[0]; ++i) ++count[std::size_t(d.kind[std::size_t(g.padded_index(i, j, l))])];
  d.omega.reserve(count[0]);
  d.gamma.reserve(count[1]);
  d.gap.reserve(count[2]);
  for (std::int64_t l = 0; l < g.cells[2]; ++l)
    for (std::int64_t j = 0; j < g.cells[1]; ++j)
      for (std::int64_t i = 0; i < g.cells[0]; ++i) {
        std::int64_t n = g.padded_index(i, j, l);
        switch (d.kind[std::size_t(n)]) {
          case NodeKind::omega: d.omega.push_back(n); break;
          case NodeKind::gamma: d.gamma.push_back(n); break;
          case NodeKind::gap: d.gap.push_back(n); break;
        }
      }
  return d;
}

}  // namespace horizon::engine
