// The exact solution of the EC box problem without its cutouts for data along one axis (time.lift: box): conditions,
// the kernel's planes, the modes of the reflections, the Dirichlet layers.
#include "horizon/diffusion/box_lift.hpp"

#include <array>
#include <cmath>
#include <stdexcept>

#include <Eigen/Dense>
#include <fmt/format.h>

#include "horizon/diffusion/kernel.hpp"
#include "horizon/engine/constraints.hpp"

namespace horizon::diffusion {
namespace {

constexpr const char* kAxes = "xyz";

const Face* find_face(const BoundarySpec& b, int axis, int sign) {
  for (const Face& f : b.outer)
    if (f.axis == axis && f.sign == sign) return &f;
  return nullptr;
}

// The value of a face's data, or NaN when it depends on a variable (x, y, z, t).
double constant_value(const Face& f) { return f.value.constant().value_or(std::nan("")); }

// First and last node index of the Omega box along the axis of its faces lo and hi (the outermost layers).
std::array<std::int64_t, 2> box_nodes(const Grid& g, const Face& lo, const Face& hi) {
  return {first_inner_layer(g, lo), first_inner_layer(g, hi)};
}

// Does the nearest-node mirror (Constraints, Mirror::nearest) take every Gamma node layer + s k within delta of face
// f (outward sign s) to layer - s (k - half)? half = 0: reflection about the outermost layer; 1: about the midpoint.
bool mirrors_as(const Grid& g, const Face& f, std::int64_t layer, double delta, int half) {
  const int a = f.axis, s = f.sign;
  const double b = f.position;
  const std::int64_t depth = std::int64_t(std::floor(delta / g.spacing[a] + 1e-9));
  for (std::int64_t k = 1; k <= depth; ++k) {
    const double xg = g.coord(a, layer + s * k);
    if (!(s * (xg - b) > 0)) return false;
    if (nearest_mirror_layer(g, f, xg) != layer - s * (k - half)) return false;
  }
  return true;
}

// 0: whole-sample, 1: half-sample, -1: neither.
int mirror_kind(const Grid& g, const Face& f, std::int64_t layer, double delta) {
  for (int half = 0; half < 2; ++half)
    if (mirrors_as(g, f, layer, delta, half)) return half;
  return -1;
}

std::int64_t stencil_reach(const Grid& g, int a, double delta) {
  return std::min<std::int64_t>(g.cells[a] / 2, std::int64_t(std::floor(delta / g.spacing[a] + 1e-9)));
}

// The axis the lift varies along (the Dirichlet axis, else the one u0 depends on), or what stands in the way.
int lift_axis(const DiffusionSpec& s, std::string& why) {
  const Grid& g = s.grid;
  int daxis = -1;
  for (int a = 0; a < g.dim; ++a)
    if (const Face* f = find_face(s.boundary, a, -1); f && f->type == BcType::dirichlet) daxis = a;
  std::vector<int> dep;
  for (int a = 0; a < g.dim; ++a)
    if (!s.initial.independent_of(std::string(1, kAxes[a]))) dep.push_back(a);
  if (!s.initial.independent_of("u") || !s.initial.independent_of("t")) {
    why = "an initial condition of x, y, z alone";
    return -1;
  }
  if (daxis >= 0) {
    for (int a : dep)
      if (a != daxis) {
        why = fmt::format("an initial condition that varies along the Dirichlet axis {} only (it depends on {})",
                          kAxes[daxis], kAxes[a]);
        return -1;
      }
    return daxis;
  }
  if (dep.size() > 1) {
    why = "an initial condition that varies along one axis only";
    return -1;
  }
  if (dep.empty()) {
    why = "something to lift: Dirichlet faces or an initial condition that varies (constant data stay constant)";
    return -1;
  }
  return dep.front();
}

double phi1(double z) { return z == 0 ? 1.0 : std::expm1(z) / z; }

}  // namespace

std::string BoxLift::unsupported(const DiffusionSpec& s) {
  if (s.geometry) return "a box Omega (domain.omega), not a shape-defined one";
  if (s.nonlinear) return "the linear kernel";
  if (s.method != ConstraintMethod::ec) return "constraint.method: ec";
  const BoundarySpec& b = s.boundary;
  if (b.volume) return "local conditions on the box faces, not a volume constraint";
  if (b.mirror != Mirror::nearest) return "boundary.mirror: nearest";
  const Grid& g = s.grid;
  int daxis = -1;
  for (int a = 0; a < g.dim; ++a) {
    const Face* f[2] = {find_face(b, a, -1), find_face(b, a, +1)};
    for (int e = 0; e < 2; ++e)
      if (!f[e]) return fmt::format("a local condition on face {}{}", kAxes[a], e ? '+' : '-');
    const auto r = box_nodes(g, *f[0], *f[1]);
    int kind[2] = {-1, -1};
    for (int e = 0; e < 2; ++e) {
      const double v = constant_value(*f[e]);
      if (!std::isfinite(v))
        return fmt::format("constant data on the box faces (face {}: {})", f[e]->name, f[e]->value.text());
      if (f[e]->type == BcType::neumann && v != 0)
        return fmt::format("zero-flux Neumann faces (face {} has value {})", f[e]->name, v);
      kind[e] = mirror_kind(g, *f[e], r[std::size_t(e)], s.delta);
      if (kind[e] < 0)
        return fmt::format("box faces where the nearest mirror reflects about the outermost node layer or about the "
                           "midpoint beyond it (face {} lies {:.3g} spacings from its layer: change "
                           "discretization.cells or domain.box)",
                           f[e]->name, std::abs(f[e]->position - g.coord(a, r[std::size_t(e)])) / g.spacing[a]);
    }
    if (kind[0] != kind[1])
      return fmt::format("the two faces of an axis at the same offset from their node layers (faces {} and {} lie "
                         "{:.3g} and {:.3g} spacings from theirs)", f[0]->name, f[1]->name,
                         std::abs(f[0]->position - g.coord(a, r[0])) / g.spacing[a],
                         std::abs(f[1]->position - g.coord(a, r[1])) / g.spacing[a]);
    if (f[0]->type != f[1]->type)
      return fmt::format("the same condition type on both faces of an axis ({} and {} differ)", f[0]->name, f[1]->name);
    if (f[0]->type == BcType::dirichlet) {
      if (daxis >= 0)
        return fmt::format("Dirichlet faces on one axis only ({} and {} both have them)", kAxes[daxis], kAxes[a]);
      daxis = a;
      if (r[1] - r[0] <= stencil_reach(g, a, s.delta) + 1)
        return fmt::format("an Omega box longer than the horizon along {} (its two Dirichlet layers must not see each "
                           "other)", kAxes[a]);
    } else if (r[1] - r[0] < 1) {
      return fmt::format("at least 2 node layers of Omega along {}", kAxes[a]);
    }
  }
  std::string why;
  lift_axis(s, why);
  return why;
}

BoxLift::BoxLift(const DiffusionSpec& s, const std::vector<std::int64_t>& omega) {
  if (const std::string why = unsupported(s); !why.empty()) throw std::invalid_argument("time.lift: box needs " + why);
  const Grid& g = s.grid;
  std::string why;
  axis_ = lift_axis(s, why);
  const int a = axis_;
  const Face& lo = *find_face(s.boundary, a, -1);
  px_ = g.padded_x();
  ny_ = g.cells[1];
  for (int b = 0; b < g.dim; ++b)
    box_[std::size_t(b)] = box_nodes(g, *find_face(s.boundary, b, -1), *find_face(s.boundary, b, +1));
  const auto r = box_[std::size_t(a)];
  first_ = r[0];
  n_ = r[1] - r[0] + 1;
  const bool dirichlet = lo.type == BcType::dirichlet;
  const int half = mirror_kind(g, lo, r[0], s.delta);
  layers_ = dirichlet && !half;
  m_ = layers_ ? n_ - 2 : n_;
  const std::int64_t r0 = layers_ ? 1 : 0;  // the first node the modes carry
  const double gb = dirichlet ? constant_value(lo) : 0.0;
  const double gt = dirichlet ? constant_value(*find_face(s.boundary, a, +1)) : 0.0;

  // mu_bar(p) = sum over the stencil's plane at offset p along a of mu dV (periodic minimum image, p >= 0).
  const std::int64_t M = stencil_reach(g, a, s.delta);
  std::vector<double> mb(std::size_t(M + 1), 0.0);
  {
    const std::vector<double> mu = sample_kernel(g, s.kernel);
    const double dV = g.cell_volume();
    for (std::int64_t l = 0; l < g.cells[2]; ++l)
      for (std::int64_t j = 0; j < g.cells[1]; ++j)
        for (std::int64_t i = 0; i < g.cells[0]; ++i) {
          const std::int64_t idx[3] = {i, j, l};
          const std::int64_t p = idx[a];
          if (p <= M) mb[std::size_t(p)] += mu[std::size_t(g.padded_index(i, j, l))] * dV;
        }
  }
  const double beta = discrete_beta(g, s.kernel), nu = s.nu;
  c_ = nu * (mb[0] - beta);

  // Modes: DCT-I / DST-I (whole-sample), DCT-II / DST-II (half-sample); phi_k(r) on every node r of B.
  auto theta = [&](std::int64_t k) {
    return M_PI * double(dirichlet ? k + 1 : k) / double(half ? n_ : n_ - 1);
  };
  phi_.assign(std::size_t(m_ * n_), 0.0);
  lambda_.resize(std::size_t(m_));
  for (std::int64_t k = 0; k < m_; ++k) {
    const double th = theta(k);
    double sum = mb[0];
    for (std::int64_t p = 1; p <= M; ++p) sum += 2.0 * mb[std::size_t(p)] * std::cos(th * double(p));
    lambda_[std::size_t(k)] = nu * (sum - beta);
    for (std::int64_t q = 0; q < n_; ++q) {
      const double x = th * (double(q) + 0.5 * half);
      phi_[std::size_t(k * n_ + q)] = dirichlet ? std::sin(x) : std::cos(x);
    }
  }

  // The lift (u_b on the Dirichlet layers, whole-sample, or midpoints, half-sample) and e0 = u0 - l on B's nodes.
  ell_.resize(std::size_t(n_));
  for (std::int64_t q = 0; q < n_; ++q)
    ell_[std::size_t(q)] = !dirichlet ? 0.0
                           : half    ? gb + (gt - gb) * (double(q) + 0.5) / double(n_)
                                     : gb + (gt - gb) * double(q) / double(n_ - 1);
  std::vector<double> e0(static_cast<std::size_t>(n_));
  {
    std::vector<double> vars = {0, 0, 0, 0, 0, s.delta, s.nu};  // x y z u t delta nu
    for (int b = 0; b < g.dim; ++b) vars[std::size_t(b)] = 0.5 * (s.domain.omega_lo[b] + s.domain.omega_hi[b]);
    for (std::int64_t q = 0; q < n_; ++q) {
      vars[std::size_t(a)] = g.coord(a, first_ + q);
      e0[std::size_t(q)] = s.initial(vars.data()) - ell_[std::size_t(q)];
    }
  }
  // Mode coefficients: solve Phi o0 = e0 on the nodes the modes carry (Phi is square and orthogonal up to weights).
  Eigen::MatrixXd P(m_, m_);
  for (std::int64_t q = 0; q < m_; ++q)
    for (std::int64_t k = 0; k < m_; ++k) P(q, k) = phi_[std::size_t(k * n_ + r0 + q)];
  const Eigen::PartialPivLU<Eigen::MatrixXd> lu(P);
  Eigen::VectorXd rhs(m_);
  for (std::int64_t q = 0; q < m_; ++q) rhs(q) = e0[std::size_t(r0 + q)];
  const Eigen::VectorXd o0 = lu.solve(rhs);
  o0_.assign(o0.data(), o0.data() + m_);
  a_.assign(std::size_t(m_), 0.0);
  if (layers_) {  // the layers' coupling nu mu_bar(p) to the planes p = 1..M from each, projected on the modes
    eb0_ = e0.front();
    et0_ = e0.back();
    Eigen::VectorXd src = Eigen::VectorXd::Zero(m_);
    for (std::int64_t q = 1; q <= n_ - 2; ++q) {
      const std::int64_t pb = q, pt = n_ - 1 - q;
      double v = 0;
      if (pb <= M) v += nu * mb[std::size_t(pb)] * eb0_;
      if (pt <= M) v += nu * mb[std::size_t(pt)] * et0_;
      src(q - 1) = v;
    }
    const Eigen::VectorXd A = lu.solve(src);
    a_.assign(A.data(), A.data() + m_);
  }

  layer_.resize(omega.size());
  for (std::size_t qn = 0; qn < omega.size(); ++qn) {
    const std::int64_t q = box_layer(omega[qn]);
    if (q < 0) throw std::logic_error("BoxLift: an Omega node outside the Omega box");
    layer_[qn] = std::uint32_t(q);
  }
}

std::int64_t BoxLift::box_layer(std::int64_t padded) const {
  const std::int64_t ijk[3] = {padded % px_, (padded / px_) % ny_, padded / px_ / ny_};
  for (int b = 0; b < 3; ++b)
    if (ijk[b] < box_[std::size_t(b)][0] || ijk[b] > box_[std::size_t(b)][1]) return -1;
  return ijk[axis_] - first_;
}

std::int64_t BoxLift::axis_layer(std::int64_t padded) const {
  const std::int64_t ijk[3] = {padded % px_, (padded / px_) % ny_, padded / px_ / ny_};
  const auto& r = box_[std::size_t(axis_)];
  return ijk[axis_] < r[0] || ijk[axis_] > r[1] ? -1 : ijk[axis_] - first_;
}

void BoxLift::tables(double t, double* w, double* wdot) const {
  std::vector<double> o(static_cast<std::size_t>(m_)), od(static_cast<std::size_t>(m_));
  const double ect = std::exp(c_ * t);
  for (std::int64_t k = 0; k < m_; ++k) {
    const double lam = lambda_[std::size_t(k)], el = std::exp(lam * t), d = c_ - lam;
    double v = el * o0_[std::size_t(k)], vd = lam * v;
    if (layers_) {  // (exp(c t) - exp(lam t)) / (c - lam), stably where (c - lam) t is small
      const double ph = std::abs(d) * t > 1e-2 ? (ect - el) / d : el * t * phi1(d * t);
      v += a_[std::size_t(k)] * ph;
      vd = lam * v + a_[std::size_t(k)] * ect;
    }
    o[std::size_t(k)] = v;
    od[std::size_t(k)] = vd;
  }
  for (std::int64_t q = 0; q < n_; ++q) {
    double e = 0, ed = 0;
    for (std::int64_t k = 0; k < m_; ++k) {
      const double p = phi_[std::size_t(k * n_ + q)];
      e += p * o[std::size_t(k)];
      ed += p * od[std::size_t(k)];
    }
    if (layers_ && (q == 0 || q == n_ - 1)) {
      const double e0 = q == 0 ? eb0_ : et0_;
      e = e0 * ect;
      ed = c_ * e0 * ect;
    }
    if (w) w[q] = ell_[std::size_t(q)] + e;
    if (wdot) wdot[q] = ed;
  }
}

}  // namespace horizon::diffusion
