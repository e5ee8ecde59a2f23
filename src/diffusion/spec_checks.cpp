// The diffusion reader's input checks: cutout geometry, probes, kernel constants, stability rate, expressions on the grid, memory.
#include "spec_checks.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>

#include "horizon/core/limits.hpp"
#include "horizon/core/text.hpp"
#include "horizon/diffusion/preflight.hpp"
#include "horizon/diffusion/stepper.hpp"
#include "horizon/engine/node_function.hpp"

namespace horizon::diffusion {
namespace {

const char* kAxes = "xyz";
using Point = std::array<double, 3>;

std::string point_text(const Point& p, int dim) {
  return fmt::format("({})", fmt::join(std::vector<double>(p.begin(), p.begin() + dim), ", "));
}

// Nodes visited by the expression checks: every node up to 2^22 of them, else every k-th along each axis.
std::array<std::int64_t, 3> strides(const Grid& g) {
  std::array<std::int64_t, 3> st{1, 1, 1};
  const double n = double(g.nodes()), cap = double(1 << 22);
  if (n > cap) {
    const std::int64_t k = std::int64_t(std::ceil(std::pow(n / cap, 1.0 / g.dim)));
    for (int a = 0; a < g.dim; ++a) st[std::size_t(a)] = k;
  }
  return st;
}

struct Bad {
  bool found = false;
  Point x{0, 0, 0};
  double value = 0;
};

// The first visited node p (in storage order) with where(p) where e(p, u(p), t) is not finite (u = u0 when `u0` is
// given, else 0), on at most the run's `threads` (capped to the CPUs), OpenMP's default team (--threads) and 8 threads:
// a run on one thread starts no OpenMP worker.
Bad first_nonfinite(const Expression& e, const Grid& g, const std::function<bool(const Point&)>& where, double t,
                    const Expression* u0, double delta, double nu, int run_threads) {
  const auto st = strides(g);
  const std::int64_t nl = (g.cells[2] + st[2] - 1) / st[2];
  Bad bad;
  std::int64_t best = -1;
  const int threads = std::max(1, std::min({capped_threads(run_threads), omp_get_max_threads(), 8}));
  std::vector<Expression> copies(std::size_t(threads), e), ucopies;
  if (u0) ucopies.assign(std::size_t(threads), *u0);
#pragma omp parallel for num_threads(threads) schedule(dynamic)
  for (std::int64_t lq = 0; lq < nl; ++lq) {
    const int th = omp_get_thread_num();
    const std::int64_t l = lq * st[2];
    for (std::int64_t j = 0; j < g.cells[1]; j += st[1])
      for (std::int64_t i = 0; i < g.cells[0]; i += st[0]) {
        const Point p = node_point(g, i, j, l);
        if (!where(p)) continue;
        const double u = u0 ? ucopies[std::size_t(th)]({p[0], p[1], p[2], 0.0, 0.0, delta, nu}) : 0.0;
        const double v = copies[std::size_t(th)]({p[0], p[1], p[2], u, t, delta, nu});
        if (std::isfinite(v) && std::isfinite(u)) continue;
        const std::int64_t lin = (l * g.cells[1] + j) * g.cells[0] + i;
#pragma omp critical(horizon_first_nonfinite)
        if (best < 0 || lin < best) {
          best = lin;
          bad.found = true;
          bad.x = p;
          bad.value = std::isfinite(u) ? v : u;
        }
      }
  }
  return bad;
}

void refuse(const DeckNode& node, const std::string& key, const Bad& b, int dim, double t, const std::string& text,
            bool time_dep) {
  node.fail_at(key, fmt::format("'{}' is not finite at x = {}{}: {} (NaN or inf would poison the run)",
                                text::trimmed(text).substr(0, 200), point_text(b.x, dim),
                                time_dep ? fmt::format(", t = {:.6g}", t) : std::string(),
                                std::isnan(b.value) ? std::string("NaN") : fmt::format("{}", b.value)));
}

// Is the node at p (a grid node) in Omega? Box decks: the box minus the cutouts; shapes: the classification.
std::function<bool(const Point&)> omega_test(const DiffusionSpec& s) {
  const Grid& g = s.grid;
  if (!s.geometry) return [&g, &s](const Point& p) { return in_omega(g, s.domain, p); };
  const std::vector<NodeKind>& kind = s.geometry->domain.kind;
  return [&g, &kind](const Point& p) {
    std::array<std::int64_t, 3> idx{0, 0, 0};
    for (int a = 0; a < g.dim; ++a) {
      const std::int64_t q = std::llround((p[a] - g.lo[a]) / g.spacing[a]);
      idx[std::size_t(a)] = ((q % g.cells[a]) + g.cells[a]) % g.cells[a];
    }
    return kind[std::size_t(g.padded_index(idx[0], idx[1], idx[2]))] == NodeKind::omega;
  };
}

}  // namespace

void check_cutout_geometry(const DeckNode& c, int dim, std::size_t index, const Shape& sh, const DiffusionSpec& s) {
  Point lo{0, 0, 0}, hi{0, 0, 0};
  for (int a = 0; a < dim; ++a) {
    switch (sh.type) {
      case Shape::Type::box: lo[a] = sh.lo[a]; hi[a] = sh.hi[a]; break;
      case Shape::Type::sphere: lo[a] = sh.center[a] - sh.radius; hi[a] = sh.center[a] + sh.radius; break;
      case Shape::Type::cylinder: {
        const double r = a == sh.axis ? sh.half_length : sh.radius;
        lo[a] = sh.center[a] - r;
        hi[a] = sh.center[a] + r;
        break;
      }
    }
  }
  const DomainSpec& d = s.domain;
  bool outside = false;
  for (int a = 0; a < dim; ++a) {
    const double tol = 1e-9 * s.grid.spacing[a];
    if (hi[a] <= d.omega_lo[a] + tol || lo[a] >= d.omega_hi[a] - tol) outside = true;
  }
  if (outside)
    c.fail(fmt::format("cutout {} lies entirely outside the Omega box: it removes nothing (move it or delete it)", index));
  for (int a = 0; a < dim; ++a)
    for (int sgn : {-1, +1}) {
      const double tol = 1e-9 * s.grid.spacing[a];
      const double b = sgn < 0 ? d.omega_lo[a] : d.omega_hi[a];
      if (!(sgn < 0 ? lo[a] < b - tol : hi[a] > b + tol)) continue;
      const std::string face = fmt::format("{}{}", kAxes[a], sgn < 0 ? '-' : '+');
      std::string why;
      const Face* f = nullptr;
      for (const Face& o : s.boundary.outer)
        if (o.axis == a && o.sign == sgn) f = &o;
      if (!f || f->type != BcType::neumann || f->value.constant() != std::optional<double>(0.0))
        why = fmt::format("boundary.{} is not a zero-flux Neumann face", face);
      else if (!symmetry_plane_on_nodes(s.grid, *f))
        why = fmt::format("the face {} at {} lies neither on a node layer nor midway between two (the mirror would "
                          "not map nodes to nodes)", face, b);
      else if (std::abs(lo[a] + hi[a] - 2 * b) > 1e-9 * s.grid.spacing[a] * 1e3)
        why = fmt::format("the cutout is not symmetric about the face {} (it spans [{}, {}] on that axis)", face, lo[a],
                          hi[a]);
      else if (index < s.boundary.cutout_volume.size() && s.boundary.cutout_volume[index])
        why = "a cutout with a volume constraint (boundary.volume) cannot cross it (its nodes beyond the plane would "
              "mirror onto its own nodes)";
      else if (index < s.boundary.cutout_faces.size()) {
        // The cutout's two faces on this axis: the one beyond the plane is never used (its nodes take the mirror
        // first), so it must say what the one inside says.
        const Face* pair[2] = {nullptr, nullptr};
        for (const Face& cf : s.boundary.cutout_faces[index])
          if (cf.axis == a) pair[cf.position < b ? 0 : 1] = &cf;
        if (pair[0] && pair[1] &&
            (pair[0]->type != pair[1]->type || text::squeezed(pair[0]->value.text()) != text::squeezed(pair[1]->value.text())))
          why = fmt::format("its faces {} and {} on either side of the plane carry different conditions (the one beyond "
                            "the plane would be ignored)", pair[0]->name, pair[1]->name);
      }
      if (!why.empty())
        c.fail(fmt::format("cutout {} crosses the face {} of the Omega box: cutouts must lie inside Omega, except across "
                           "a symmetry plane (a zero-flux Neumann face on or midway between node layers, the cutout "
                           "symmetric about it); here {} (to cut Omega's edge, make the Omega box smaller)",
                           index, face, why));
    }
}

// Is face f a plane about which the nearest mirror maps nodes onto nodes exactly: on a node layer (whole-sample) or
// midway between two (half-sample)?
bool symmetry_plane_on_nodes(const Grid& g, const Face& f) {
  const double q = (f.position - g.lo[f.axis]) / g.spacing[f.axis];
  const double twice = 2 * q;
  return std::abs(twice - std::round(twice)) < 1e-9 * std::max(1.0, std::abs(twice));
}

double normalization_constant(KernelType type, const std::string& normalize, const Grid& g, double delta,
                              const DeckNode& k) {
  const double pi = std::numbers::pi;
  if (normalize == "discrete") {
    const double m = discrete_second_moment(g, Kernel(type, delta, 1.0));
    if (!(m > 0) || !std::isfinite(m))
      k.fail_at("normalize", fmt::format("the kernel's discrete second moment is {}: no constant normalises it", m));
    return 2.0 / m;
  }
  // continuum: c with integral of c mu~(|xi|) xi_x^2 dxi = 2 (so nu L x^2 = 2 nu), mu~ the kernel with c = 1.
  const int dim = g.dim;
  const double d = delta;
  switch (type) {
    case KernelType::conic: return dim == 1 ? 12 / (d * d * d) : dim == 2 ? 40 / (pi * std::pow(d, 4)) : 45 / (pi * std::pow(d, 5));
    case KernelType::constant: return dim == 1 ? 3 / (d * d * d) : dim == 2 ? 8 / (pi * std::pow(d, 4)) : 15 / (2 * pi * std::pow(d, 5));
    case KernelType::inverse_square: return dim == 1 ? 2 * pi * d * d / 9 : dim == 2 ? 8 * d / 9 : 1.0;
    case KernelType::expression: return 1.0;
  }
  return 1.0;
}

double stability_rate(const DeckNode& root, const DiffusionSpec& s) {
  double factor = 1;
  if (s.nonlinear) {  // F = max|f| max|h| over the nodes at t = 0 with u0 (a heuristic for the linearised rate)
    NodeFunction u0(s.initial, s.grid, s.delta, s.nu, 1);
    NodeFunction f(s.nonlinear->f, s.grid, s.delta, s.nu, 1), h(s.nonlinear->h, s.grid, s.delta, s.nu, 1);
    std::vector<double> u(std::size_t(s.grid.padded_size())), fv(u.size()), hv(u.size());
    u0.evaluate(nullptr, 0, u.data());
    f.evaluate(u.data(), 0, fv.data());
    h.evaluate(u.data(), 0, hv.data());
    double mf = 0, mh = 0;
    for (std::size_t n = 0; n < u.size(); ++n) {
      mf = std::max(mf, std::abs(fv[n]));
      mh = std::max(mh, std::abs(hv[n]));
    }
    factor = std::max(mf * mh, 1e-300);
    if (!std::isfinite(factor)) {
      const DeckNode nl = root.child("nonlinear");
      nl.fail_at(std::isfinite(mf) ? "h" : "f",
                 fmt::format("max |f| max |h| over the grid with u0 is {} x {}: not finite (the stability limit, and the "
                             "run, would overflow)", mf, mh));
    }
  }
  const double rate = stiffness_rate(s.grid, s.kernel, s.nu, factor, s.method, s.penalty);
  if (!std::isfinite(rate) || !(rate > 0))
    root.fail_at("diffusivity", fmt::format("the operator's spectral radius nu F (beta^N - min mu_hat) = {} x {} x ... = {} "
                                            "is not a finite positive number: diffusivity {} (or kernel.c) is too large",
                                            s.nu, factor, rate, s.nu));
  return rate;
}

void check_probe(const DeckNode& p, std::size_t index, const Point& x, const DiffusionSpec& s) {
  const Grid& g = s.grid;
  std::array<std::int64_t, 3> idx{0, 0, 0};
  for (int a = 0; a < g.dim; ++a) {
    const std::int64_t q = std::llround((x[a] - g.lo[a]) / g.spacing[a]);
    idx[std::size_t(a)] = ((q % g.cells[a]) + g.cells[a]) % g.cells[a];
  }
  const Point node = node_point(g, idx[0], idx[1], idx[2]);
  if (s.geometry) {  // a shape-defined Omega: its classification (checked once build_geometry has made it)
    const auto& kind = s.geometry->domain.kind;
    if (kind.empty()) return;
    const NodeKind k = kind[std::size_t(g.padded_index(idx[0], idx[1], idx[2]))];
    if (k == NodeKind::omega) return;
    p.fail(fmt::format("probe {} at {}: its nearest node {} is {} of the shape-defined Omega, where u is a fictitious "
                       "(constrained) value; put the probe in Omega", index, point_text(x, g.dim),
                       point_text(node, g.dim), k == NodeKind::gamma ? "a Gamma node outside" : "outside"));
  }
  if (in_omega(g, s.domain, node)) return;
  std::string where = "outside the Omega box";
  for (std::size_t c = 0; c < s.domain.cutouts.size(); ++c)
    if (s.domain.cutouts[c].contains(node, g.dim)) where = fmt::format("inside cutout {}", c);
  p.fail(fmt::format("probe {} at {}: its nearest node {} is {}, where u is a fictitious (constrained) value; put the "
                     "probe in Omega", index, point_text(x, g.dim), point_text(node, g.dim), where));
}

void check_expressions(const DeckNode& root, const DiffusionSpec& s) {
  const Grid& g = s.grid;
  const int dim = g.dim;
  const double T = s.time.t_final;
  const auto omega = omega_test(s);
  auto off_omega = [&](const Point& p) { return !omega(p); };
  auto at_times = [&](const Expression& e, const DeckNode& node, const std::string& key,
                      const std::function<bool(const Point&)>& where, const Expression* u0) {
    const bool td = !e.independent_of("t");
    for (double t : td ? std::vector<double>{0.0, T} : std::vector<double>{0.0}) {
      Bad b = first_nonfinite(e, g, where, t, u0, s.delta, s.nu, s.threads);
      if (b.found) refuse(node, key, b, dim, t, e.text(), td);
    }
  };
  at_times(s.initial, root, "initial", omega, nullptr);
  if (s.source) at_times(*s.source, root, "source", omega, nullptr);
  if (s.exact) at_times(*s.exact, root, "exact", omega, nullptr);
  if (s.nonlinear) {
    const DeckNode nl = root.child("nonlinear");
    at_times(s.nonlinear->f, nl, "f", [](const Point&) { return true; }, &s.initial);
    at_times(s.nonlinear->h, nl, "h", [](const Point&) { return true; }, &s.initial);
  }
  const DeckNode bnd = root.child("boundary");
  if (s.boundary.volume) at_times(*s.boundary.volume, bnd, "volume", off_omega, nullptr);
  if (s.geometry && s.geometry->volume) at_times(*s.geometry->volume, bnd, "volume", off_omega, nullptr);
  for (const Face& f : s.boundary.outer) {  // on the face plane, over the Omega box
    auto on_face = [&](const Point& p) {
      for (int a = 0; a < dim; ++a)
        if (a != f.axis && (p[a] < s.domain.omega_lo[a] - 1e-9 || p[a] > s.domain.omega_hi[a] + 1e-9)) return false;
      return true;
    };
    Grid plane = g;  // the face's nodes: the grid with the face's coordinate on its axis
    plane.cells[std::size_t(f.axis)] = 1;
    plane.lo[std::size_t(f.axis)] = f.position;
    Bad b;
    const bool td = !f.value.independent_of("t");
    for (double t : td ? std::vector<double>{0.0, T} : std::vector<double>{0.0})
      if ((b = first_nonfinite(f.value, plane, on_face, t, nullptr, s.delta, s.nu, s.threads)).found)
        refuse(bnd.child(f.name), "value", b, dim, t, f.value.text(), td);
  }
  const DeckNode dom = root.child("domain");
  for (std::size_t c = 0; c < s.domain.cutouts.size(); ++c) {
    const DeckNode cb = dom.child("cutouts").at(c);
    if (s.boundary.cutout_volume[c]) {
      const Shape& sh = s.domain.cutouts[c];
      at_times(*s.boundary.cutout_volume[c], cb.child("boundary"), "volume",
               [&](const Point& p) { return sh.contains(p, dim); }, nullptr);
    }
    for (const Face& f : s.boundary.cutout_faces[c]) {
      Grid plane = g;
      plane.cells[std::size_t(f.axis)] = 1;
      plane.lo[std::size_t(f.axis)] = f.position;
      const Shape& sh = s.domain.cutouts[c];
      auto on_face = [&](const Point& p) {
        Point q = p;
        q[f.axis] = f.position - f.sign * 1e-9;  // just inside the cutout, on its face
        return sh.contains(q, dim);
      };
      const bool td = !f.value.independent_of("t");
      for (double t : td ? std::vector<double>{0.0, T} : std::vector<double>{0.0}) {
        Bad b = first_nonfinite(f.value, plane, on_face, t, nullptr, s.delta, s.nu, s.threads);
        if (b.found) refuse(cb.child("boundary").child(f.name), "value", b, dim, t, f.value.text(), td);
      }
    }
  }
}

void check_domain_not_empty(const DeckNode& root, const DiffusionSpec& s) {
  engine::require_omega_nodes(root, s.grid, s.domain, "refine discretization.cells");  // a cutout may cover all of it
}

void check_domain(const DeckNode& root, const DiffusionSpec& s) {
  if (s.geometry) return;  // shapes: geometry::classify and the map builder check their domain
  const Grid& g = s.grid;
  const DomainSpec& d = s.domain;
  // The periodic box must not let one node line serve both ends of Omega: when Omega's extreme nodes sit exactly delta
  // from the box's end on both sides and the kernel is nonzero at |xi| = delta, the end line's (fictitious) value,
  // set by one face, reaches the nodes at the other face through the periodic wrap (found with the geometry layer's
  // convergence tests: the error stops converging).
  if (!d.gamma_complement && s.kernel(s.delta) != 0.0) {
    for (int a = 0; a < g.dim; ++a) {
      const double h = g.spacing[a], end = g.lo[a] + double(g.cells[a]) * h;
      const double first = g.lo[a] + std::ceil((d.omega_lo[a] - g.lo[a]) / h - 1e-9) * h;
      const double last = g.lo[a] + std::floor((d.omega_hi[a] - g.lo[a]) / h + 1e-9) * h;
      const double below = first - g.lo[a], above = end - last;
      if (below + above <= 2 * s.delta * (1 + 1e-12) + 1e-9 * h && below >= s.delta * (1 - 1e-9) &&
          above >= s.delta * (1 - 1e-9))
        root.child("domain").fail_at(
            "box", fmt::format("on axis {} Omega's end nodes ({} and {}) are exactly the horizon {} from the periodic box "
                               "[{}, {}) on both sides: the box's end node line would serve both faces through the "
                               "periodic wrap, and the kernel is nonzero at |xi| = delta; enlarge domain.box by one spacing "
                               "({}) on each side", kAxes[a], first, last, s.delta, g.lo[a], end, h));
    }
  }
  if (s.boundary.volume) return;  // no mirrors
  // Local conditions mirror Gamma nodes up to delta beyond a face to points up to delta (plus a spacing for the
  // interpolation) inside it: Omega must be that thick behind every face that carries a condition.
  for (int a = 0; a < g.dim; ++a) {
    const double need = s.delta + g.spacing[a];
    const double width = d.omega_hi[a] - d.omega_lo[a];
    if (width < need * (1 - 1e-9))
      root.fail_at("horizon", fmt::format("Omega is {} wide on axis {}, thinner than the horizon {} plus a spacing {}: the "
                                          "fictitious-node mirrors of its faces would leave Omega (use a smaller horizon, "
                                          "a finer grid, or boundary.volume)", width, kAxes[a], s.delta, g.spacing[a]));
  }
  for (std::size_t c = 0; c < d.cutouts.size(); ++c)
    for (const Face& f : s.boundary.cutout_faces[c]) {
      const int a = f.axis;
      if (!engine::within_omega_box(g, d, f)) continue;  // beyond a symmetry plane the cutout crosses
      const double need = s.delta + g.spacing[a];
      const double room = f.sign > 0 ? f.position - d.omega_lo[a] : d.omega_hi[a] - f.position;  // towards Omega
      if (room < need * (1 - 1e-9))
        root.child("domain").fail_at("cutouts", fmt::format("cutout {}'s face {} is {} from the Omega box's face, closer "
                                                            "than the horizon {} plus a spacing: its mirrors would leave "
                                                            "Omega", c, f.name, room, s.delta));
    }
}

namespace {

// The memory model's geometry terms: after the build its node counts and map bytes; before, the bounding box's
// counts and the bytes per Gamma node measured in docs/geometry.md (2D / 3D, Dirichlet or with Neumann pieces).
void geometry_memory(const DiffusionSpec& s, MemoryModel& m) {
  const GeometryDomain& gd = *s.geometry;
  m.geometry = true;
  m.volume_bc = gd.volume.has_value();
  m.interpolate = gd.mirror.mirror == Mirror::interpolate;
  if (!gd.domain.kind.empty()) {
    m.omega = std::int64_t(gd.domain.omega.size());
    m.gamma = std::int64_t(gd.domain.gamma.size());
    m.map_bytes_per_gamma = gd.stats.gamma ? gd.stats.bytes_per_gamma() : 0.0;
    return;
  }
  bool neumann = false, time = false;
  for (const auto& r : gd.regions) {
    neumann = neumann || r.type == BcType::neumann;
    time = time || !r.value.independent_of("t");
  }
  const bool d2 = s.grid.dim == 2;
  m.map_bytes_per_gamma = !m.interpolate ? 21.0 : neumann ? (d2 ? 36.0 : 37.0) : (d2 ? 31.0 : 35.0);
  if (time) m.map_bytes_per_gamma += m.interpolate ? (d2 ? 55.0 : 80.0) : 48.0;
}

}  // namespace

std::string boundary_time_dependence(const DiffusionSpec& s, bool with_geometry) {
  for (const auto& f : s.boundary.outer)
    if (!f.value.independent_of("t")) return "a boundary face value";
  for (const auto& list : s.boundary.cutout_faces)
    for (const auto& f : list)
      if (!f.value.independent_of("t")) return "a cutout face value";
  for (const auto& v : s.boundary.cutout_volume)
    if (v && !v->independent_of("t")) return "a cutout volume value";
  if (s.boundary.volume && !s.boundary.volume->independent_of("t")) return "boundary.volume";
  if (with_geometry && s.geometry) {
    if (s.geometry->volume && !s.geometry->volume->independent_of("t")) return "boundary.volume";
    for (const auto& r : s.geometry->regions)
      if (!r.value.independent_of("t")) return "a boundary region value";
  }
  return "";
}

preflight::MemoryEstimate preflight_memory(const DeckNode& root, const DiffusionSpec& s) {
  MemoryModel m;
  m.grid = s.grid;
  m.integrator = s.time.integrator;
  m.direct = s.direct;
  m.serial = s.backend != engine::Backend::mpi;
  m.f32 = s.precision == Precision::f32;
  m.fused = s.fused();
  m.vp = s.method == ConstraintMethod::vp;
  m.nonlinear = s.nonlinear.has_value();
  if (s.nonlinear) {
    m.nonlinear_same = text::same_expression(s.nonlinear->f.text(), s.nonlinear->h.text());
    m.f_identity = text::squeezed(s.nonlinear->f.text()) == "u";
    m.h_identity = text::squeezed(s.nonlinear->h.text()) == "u";
  }
  m.source = s.source.has_value();
  m.exact = s.exact.has_value();
  m.volume_bc = s.boundary.volume.has_value();
  m.interpolate = s.boundary.mirror == Mirror::interpolate;
  m.bc_time = !boundary_time_dependence(s, false).empty();
  m.krylov_restart = s.time.krylov.restart;
  m.rational_degree = s.time.rational_degree;
  m.lift = s.time.lift == "box";
  m.adaptive = s.time.adaptive;
  m.delta = s.delta;
  auto og = estimate_omega_gamma(s.grid, s.domain, s.delta);
  m.omega = og[0];
  m.gamma = og[1];
  if (s.geometry) geometry_memory(s, m);
  m.gamma_complement = s.domain.gamma_complement;
  m.fields = s.output.fields;
  m.slices = s.output.slices;
  m.checkpoints = s.output.checkpoint_every > 0 || s.output.checkpoint_interval > 0;
  if (s.fd_cells) m.fd_cells = (*s.fd_cells)[0] * (*s.fd_cells)[1] * (*s.fd_cells)[2];
  preflight::MemoryEstimate e = estimate_memory(m);
  const Grid& g = s.grid;
  preflight::check_memory(
      root.child("discretization"), "cells",
      fmt::format("cells [{}] ({} {}, {} operator)",
                  fmt::join(std::vector<std::int64_t>(g.cells.begin(), g.cells.begin() + g.dim), ", "),
                  s.time.integrator, s.steady() ? "solve" : "steps", s.direct ? "direct" : "fft"),
      e, "reduce discretization.cells");
  return e;
}

}  // namespace horizon::diffusion
