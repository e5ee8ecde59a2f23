// The mechanics system on a decomposition: void Gamma nodes, per-component fictitious-node maps, pinned nodes, loads.
#include "horizon/mechanics/system.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "horizon/core/errors.hpp"

namespace horizon::mechanics {
namespace {

engine::Face engine_face(const FaceSpec& f, int comp, const MaterialSpec& m, int dim) {
  engine::Face e;
  e.name = f.name;
  e.axis = f.axis;
  e.position = f.position;
  e.sign = f.sign;
  if (f.type == FaceType::displacement) {
    e.type = engine::BcType::dirichlet;
    e.value = f.value[std::size_t(comp)];
  } else {  // fictitious traction: q = du_comp/dn from t (the coupling terms are added separately)
    e.type = engine::BcType::neumann;
    const double mod = dim == 1 ? m.E : comp == f.axis ? m.lambda + 2 * m.mu : m.mu;
    e.value = Expression(fmt::format("({}) / ({:.17g})", f.value[std::size_t(comp)].text(), mod), mechanics_variables());
  }
  return e;
}

}  // namespace

std::array<double, 3> System::point(std::int64_t n) const {
  const Grid& g = local();
  const std::int64_t px = g.padded_x();
  return engine::node_point(g, n % px, (n / px) % g.cells[1], n / px / g.cells[1]);
}

// Gamma nodes that no condition covers become void (gap): beyond a free or body-force face, inside a free cutout.
void System::reclassify() {
  const Grid& g = local();
  const int dim = g.dim;
  auto is_void = [&](const std::array<double, 3>& p) {
    for (std::size_t c = 0; c < spec_.domain.cutouts.size(); ++c)
      if (spec_.cutout_free[c] && spec_.domain.cutouts[c].contains(p, dim)) return true;
    if (!spec_.volume.empty()) return false;
    for (const FaceSpec& f : spec_.faces) {
      const bool fict = f.type == FaceType::displacement ||
                        (f.type == FaceType::traction && f.treatment == TractionTreatment::fictitious);
      if (!fict && f.sign * (p[std::size_t(f.axis)] - f.position) > 1e-9 * g.spacing[std::size_t(f.axis)]) return true;
    }
    return false;
  };
  for (std::size_t n = 0; n < domain_.kind.size(); ++n)
    if (domain_.kind[n] == engine::NodeKind::gamma && is_void(point(std::int64_t(n)))) domain_.kind[n] = engine::NodeKind::gap;
  std::vector<std::int64_t> gamma, gap;
  for (std::int64_t n : domain_.gamma) (domain_.kind[std::size_t(n)] == engine::NodeKind::gamma ? gamma : gap).push_back(n);
  for (std::int64_t n : domain_.gap) gap.push_back(n);
  std::sort(gap.begin(), gap.end());
  domain_.gamma = std::move(gamma);
  domain_.gap = std::move(gap);
}

System::System(const MechanicsSpec& spec, std::unique_ptr<engine::Decomposition> decomposition, int threads)
    : spec_(spec), decomp_(std::move(decomposition)), threads_(threads) {
  const Grid& g = local();
  const int dim = g.dim;
  domain_ = decomp_->classify(spec.domain, spec.layer(), threads);
  reclassify();
  omega_count_ = reduction().sum(std::int64_t(domain_.omega.size()));
  if (omega_count_ == 0) throw RuntimeError("Omega holds no node: refine discretization.cells");
  // Pinned nodes: Omega nodes on a displacement face (the first such face in x-, x+, y-, ... order).
  for (std::int64_t n : domain_.omega) {
    const auto p = point(n);
    int face = -1;
    for (std::size_t fi = 0; fi < spec.faces.size() && face < 0; ++fi) {
      const FaceSpec& f = spec.faces[fi];
      if (f.type == FaceType::displacement &&
          std::abs(p[std::size_t(f.axis)] - f.position) <= 1e-9 * g.spacing[std::size_t(f.axis)])
        face = int(fi);
    }
    if (face >= 0) {
      pinned_.push_back(n);
      pinned_face_.push_back(face);
    } else {
      free_.push_back(n);
    }
  }
  pinned_value_.assign(pinned_.size(), {0, 0, 0});
  // One affine map per component (engine::Constraints), the same Gamma list for all.
  for (int c = 0; c < dim; ++c) {
    engine::BoundarySpec bs;
    if (!spec.volume.empty()) {
      bs.volume = spec.volume[std::size_t(c)];
    } else {
      for (const FaceSpec& f : spec.faces)
        if (f.type == FaceType::displacement || (f.type == FaceType::traction && f.treatment == TractionTreatment::fictitious))
          bs.outer.push_back(engine_face(f, c, spec.material, dim));
    }
    bs.cutout_faces.assign(spec.domain.cutouts.size(), {});
    bs.cutout_volume.assign(spec.domain.cutouts.size(), std::nullopt);
    for (std::size_t k = 0; k < spec.domain.cutouts.size(); ++k)
      if (!spec.cutout_free[k]) bs.cutout_volume[k] = spec.cutout_volume[k][std::size_t(c)];
    bs.mirror = engine::Mirror::interpolate;
    cons_.push_back(std::make_unique<engine::Constraints>(g, spec.domain, domain_, bs, spec.delta, spec.material.nu, threads));
  }
  if (spec.volume.empty()) build_coupling();
  std::vector<std::int64_t> needed;
  for (const auto& c : cons_) {
    const std::vector<std::int64_t> r = c->read_nodes();
    needed.insert(needed.end(), r.begin(), r.end());
  }
  for (const Term& t : coupling_) needed.push_back(t.node);
  std::sort(needed.begin(), needed.end());
  needed.erase(std::unique(needed.begin(), needed.end()), needed.end());
  exchange_ = decomp_->exchange(needed);
  // Body force: expressions, plus PeriFast's traction layers (t / delta on the Omega nodes within delta - h/2).
  for (int c = 0; c < dim; ++c) {
    body_.push_back(std::make_unique<engine::NodeFunction>(spec.body_force[std::size_t(c)], g, spec.delta, spec.material.nu, threads));
    if (!(body_.back()->is_constant() && body_.back()->constant() == 0.0)) has_body_ = true;
  }
  for (std::size_t fi = 0; fi < spec.faces.size(); ++fi) {
    const FaceSpec& f = spec.faces[fi];
    if (f.type != FaceType::traction || f.treatment != TractionTreatment::body_force) continue;
    has_body_ = true;
    const double h = g.spacing[std::size_t(f.axis)];
    for (std::int64_t n : domain_.omega) {
      const double dist = f.sign * (f.position - point(n)[std::size_t(f.axis)]);  // >= 0 inside
      if (dist > -1e-9 * h && dist < spec.delta - 0.5 * h) {
        layer_nodes_.push_back(n);
        layer_face_.push_back(int(fi));
      }
    }
  }
  layer_force_.assign(layer_nodes_.size(), {0, 0, 0});
  for (const auto& b : body_) body_time_dep_ = body_time_dep_ || b->depends_on_time();
  for (const FaceSpec& f : spec.faces)
    if (f.type != FaceType::free)
      for (const auto& e : f.value) data_time_dep_ = data_time_dep_ || !e.independent_of("t");
  for (const FaceSpec& f : spec.faces)
    if (f.type == FaceType::traction && f.treatment == TractionTreatment::body_force)
      for (const auto& e : f.value) body_time_dep_ = body_time_dep_ || !e.independent_of("t");
  op_ = std::make_unique<Operator>(spec, *decomp_, threads);
  constrained_ = reduction().sum(std::int64_t(domain_.gamma.size() + pinned_.size())) > 0;
}

System::~System() = default;

// The tangential-derivative terms of sigma n on fictitious traction faces (Gamma nodes beyond one traction face, and
// possibly displacement faces): normal component q_a += -sign lambda/(lambda + 2 mu) sum_{b != a} d_b u_b, tangential
// q_i += -sign d_i u_a, entering u_G as 2 d q (with the sign of the reflections before it); derivatives by central
// differences along the face at the first Omega node inside (at edges and corners: the nearest such node).
void System::build_coupling() {
  const Grid& g = local();
  const int dim = g.dim;
  if (dim == 1) return;
  const MaterialSpec& m = spec_.material;
  const std::int64_t px = g.padded_x();
  for (std::int64_t n : domain_.gamma) {
    auto p = point(n);
    // The faces this node lies beyond, in the engine's order (by axis): reflections through faces before the traction
    // face move the point (a displacement face flips the sign of what follows); faces after it leave the point outside,
    // so its tangential indices are clamped onto the Omega box.
    std::vector<const FaceSpec*> crossed;
    for (int ax = 0; ax < dim; ++ax)
      for (const FaceSpec& f : spec_.faces)
        if (f.axis == ax && f.sign * (p[std::size_t(ax)] - f.position) > 1e-9 * g.spacing[std::size_t(ax)]) crossed.push_back(&f);
    const FaceSpec* face = nullptr;
    int traction_faces = 0;
    for (const FaceSpec* f : crossed)
      if (f->type == FaceType::traction && f->treatment == TractionTreatment::fictitious) {
        ++traction_faces;
        face = f;
      }
    if (traction_faces != 1) continue;
    double weight = 1.0;
    for (const FaceSpec* f : crossed) {
      if (f == face) break;
      if (f->type == FaceType::displacement) weight = -weight;
      p[std::size_t(f->axis)] = 2 * f->position - p[std::size_t(f->axis)];
    }
    const int a = face->axis, s = face->sign;
    const double h = g.spacing[std::size_t(a)];
    const double dist = s * (p[std::size_t(a)] - face->position);
    std::array<std::int64_t, 3> idx{0, 0, 0};
    for (int b = 0; b < dim; ++b) {
      const double hb = g.spacing[std::size_t(b)], first = double(g.first[std::size_t(b)]);
      const std::int64_t lo = std::int64_t(std::ceil((spec_.domain.omega_lo[std::size_t(b)] - g.lo[std::size_t(b)]) / hb - 1e-9 - first));
      const std::int64_t hi = std::int64_t(std::floor((spec_.domain.omega_hi[std::size_t(b)] - g.lo[std::size_t(b)]) / hb + 1e-9 - first));
      idx[std::size_t(b)] = std::clamp<std::int64_t>(std::llround((p[std::size_t(b)] - g.lo[std::size_t(b)]) / hb - first), lo, hi);
    }
    (void)px;
    // The first node on the Omega side of the face (on the face or just inside).
    const double q = (face->position - g.lo[std::size_t(a)]) / h - double(g.first[std::size_t(a)]);
    idx[std::size_t(a)] = s > 0 ? std::int64_t(std::floor(q + 1e-9)) : std::int64_t(std::ceil(q - 1e-9));
    if (idx[std::size_t(a)] < 0 || idx[std::size_t(a)] >= g.cells[std::size_t(a)]) continue;
    auto at = [&](std::array<std::int64_t, 3> k) -> std::int64_t {
      for (int b = 0; b < 3; ++b)
        if (k[std::size_t(b)] < 0 || k[std::size_t(b)] >= g.cells[std::size_t(b)]) return -1;
      const std::int64_t id = g.padded_index(k[0], k[1], k[2]);
      return domain_.kind[std::size_t(id)] == engine::NodeKind::omega ? id : -1;
    };
    const std::int64_t k0 = at(idx);
    if (k0 < 0) continue;
    // d_b u_c at k0 as weights on nodes (central, or one-sided at an edge of the face).
    auto derivative = [&](int b, int c, double coef, int comp) {
      auto kp = idx, km = idx;
      ++kp[std::size_t(b)];
      --km[std::size_t(b)];
      const std::int64_t np = at(kp), nm = at(km);
      const double hb = g.spacing[std::size_t(b)], w = 2.0 * dist * coef * weight;
      if (np >= 0 && nm >= 0) {
        coupling_.push_back({n, comp, np, c, w / (2 * hb)});
        coupling_.push_back({n, comp, nm, c, -w / (2 * hb)});
      } else if (np >= 0) {
        coupling_.push_back({n, comp, np, c, w / hb});
        coupling_.push_back({n, comp, k0, c, -w / hb});
      } else if (nm >= 0) {
        coupling_.push_back({n, comp, k0, c, w / hb});
        coupling_.push_back({n, comp, nm, c, -w / hb});
      }
    };
    for (int b = 0; b < dim; ++b) {
      if (b == a) continue;
      derivative(b, b, -s * m.lambda / (m.lambda + 2 * m.mu), a);  // normal component
      derivative(b, a, -double(s), b);                               // tangential component b: -sign d_b u_a
    }
  }
}

void System::apply_coupling(const Fields& u) const {
  // Accumulate into a separate pass so that terms never read a Gamma value written by another term.
  for (const Term& t : coupling_) u[std::size_t(t.comp)][t.gamma] += t.w * u[std::size_t(t.from)][t.node];
}

void System::initial_mask(double* lambda) const {
  const Grid& g = local();
  std::fill(lambda, lambda + g.padded_size(), 0.0);
  for (std::int64_t n : domain_.omega) lambda[n] = 1.0;
  for (std::int64_t n : domain_.gamma) lambda[n] = 1.0;
  for (std::int64_t n : domain_.omega) {
    const auto p = point(n);
    for (const auto& c : spec_.precracks)
      if (c.contains(p, g.dim)) lambda[n] = 0.0;
  }
}

void System::set_time(double t) {
  for (auto& c : cons_) c->set_time(t);
  if (t == t_) return;
  const bool first = t_ < 0;
  t_ = t;  // the body force's time
  if (!first && !data_time_dep_) return;  // pinned and layer values: once when independent of t
  for (std::size_t k = 0; k < pinned_.size(); ++k) {
    const FaceSpec& f = spec_.faces[std::size_t(pinned_face_[k])];
    const auto p = point(pinned_[k]);
    for (int c = 0; c < dim(); ++c)
      pinned_value_[k][std::size_t(c)] = f.value[std::size_t(c)]({p[0], p[1], p[2], 0.0, t, spec_.delta, spec_.material.nu});
  }
  for (std::size_t k = 0; k < layer_nodes_.size(); ++k) {
    const FaceSpec& f = spec_.faces[std::size_t(layer_face_[k])];
    const auto p = point(layer_nodes_[k]);
    for (int c = 0; c < dim(); ++c)
      layer_force_[k][std::size_t(c)] =
          f.value[std::size_t(c)]({p[0], p[1], p[2], 0.0, t, spec_.delta, spec_.material.nu}) / spec_.delta;
  }
}

void System::constrain(const Fields& u, bool lambda_zero) {
  for (std::size_t k = 0; k < pinned_.size(); ++k)
    for (int c = 0; c < dim(); ++c) u[std::size_t(c)][pinned_[k]] = pinned_value_[k][std::size_t(c)];
  for (int c = 0; c < dim(); ++c) {
    if (exchange_) exchange_->exchange(u[std::size_t(c)]);
    if (lambda_zero) cons_[std::size_t(c)]->apply_gamma(u[std::size_t(c)]);
    else cons_[std::size_t(c)]->apply(u[std::size_t(c)]);
  }
  apply_coupling(u);
}

void System::constrain_homogeneous(const Fields& u) {
  for (std::int64_t n : pinned_)
    for (int c = 0; c < dim(); ++c) u[std::size_t(c)][n] = 0.0;
  for (int c = 0; c < dim(); ++c) {
    if (exchange_) exchange_->exchange(u[std::size_t(c)]);
    cons_[std::size_t(c)]->apply_homogeneous(u[std::size_t(c)]);
  }
  apply_coupling(u);
}

void System::body_force(const Fields& b) {
  if (body_ready_ && !body_time_dep_) return;  // b is the caller's state array: already filled
  body_ready_ = true;
  for (int c = 0; c < dim(); ++c) {
    body_[std::size_t(c)]->evaluate_at(domain_.omega, nullptr, t_, b[std::size_t(c)]);
    for (std::int64_t n : domain_.gamma) b[std::size_t(c)][n] = 0.0;
  }
  for (std::size_t k = 0; k < layer_nodes_.size(); ++k)
    for (int c = 0; c < dim(); ++c) b[std::size_t(c)][layer_nodes_[k]] += layer_force_[k][std::size_t(c)];
}

nlohmann::json System::step_cost() const {
  nlohmann::json h = exchange_ ? exchange_->report() : nlohmann::json::object();
  std::int64_t v[2] = {h.value("halo_values_received", std::int64_t(0)), h.value("halo_exchanges", std::int64_t(0))};
  reduction().sum(v, 2);
  const std::int64_t ranks = std::max(1, reduction().size());
  return {{"halo_values_per_exchange", v[0]},  // values received per exchange, summed over the ranks
          {"halo_exchanges", v[1] / ranks},
          {"halo_seconds_max", reduction().max(h.value("halo_seconds", 0.0))},
          {"fft_seconds_max", reduction().max(op_->fft_seconds())}};
}

std::unique_ptr<engine::Decomposition> make_decomposition(const MechanicsSpec& spec) {
  if (spec.backend != engine::Backend::mpi) return engine::make_serial_decomposition(spec.grid);
  engine::BoundarySpec bs;  // the mirror reach of the fictitious faces
  if (!spec.volume.empty()) bs.volume = spec.volume[0];
  std::int64_t halo = engine::mirror_reach_planes(spec.grid, spec.domain, bs, spec.layer()) + 1;
  halo = std::min<std::int64_t>(halo, spec.grid.cells[std::size_t(spec.dim() - 1)]);
  return engine::make_slab_decomposition(spec.grid, halo);
}

}  // namespace horizon::mechanics
