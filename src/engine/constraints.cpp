// Fictitious-node (App. A) and volume (eq. 36) constraints: affine maps from Omega values to Gamma values, built once.
#include "horizon/engine/constraints.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "horizon/core/errors.hpp"
#include "horizon/engine/fft.hpp"

namespace horizon::engine {
namespace {

struct Term {
  std::int64_t node;
  double w;
};

struct Builder {
  const Grid& g;
  const Domain& d;
  Mirror mirror;
  const std::vector<const Face*>& faces;  // faces crossed by this Gamma node, in processing order
  const std::vector<int>& face_ids;
  std::vector<Term> nodes;
  struct D {
    int face;
    std::array<double, 3> p;
    double coef;
  };
  std::vector<D> data;

  void add_node(const std::array<std::int64_t, 3>& idx, double w) {
    for (int a = 0; a < 3; ++a)  // a slab grid (MPI backend) is cut along its slowest axis
      if (idx[a] < 0 || idx[a] >= g.cells[a])
        throw RuntimeError(fmt::format("fictitious node: the mirror point (node index {} on axis {}) lies outside "
                                       "the grid", idx[a], a));
    std::int64_t n = g.padded_index(idx[0], idx[1], idx[2]);
    if (d.kind[std::size_t(n)] != NodeKind::omega)
      throw RuntimeError(fmt::format("fictitious node: the mirror point falls on node ({}, {}, {}) outside Omega "
                                     "(Omega thinner than the horizon there?)",
                                     g.coord(0, idx[0]), g.coord(1, idx[1]), g.coord(2, idx[2])));
    for (auto& t : nodes)
      if (t.node == n) {
        t.w += w;
        return;
      }
    nodes.push_back({n, w});
  }

  // Value at the node/point (idx, p) expressed through faces k.. (the coordinates of faces < k already mirrored).
  void expand(std::size_t k, std::array<std::int64_t, 3> idx, std::array<double, 3> p, double weight) {
    if (k == faces.size()) {
      add_node(idx, weight);
      return;
    }
    const Face& f = *faces[k];
    const int a = f.axis, s = f.sign;
    const double b = f.position, h = g.spacing[a], lo = g.lo[a];
    const std::int64_t first = g.first[a];  // node indices below are the grid's own (first != 0 on an MPI slab)
    const double xg = p[a];
    const double dist = s * (xg - b);  // > 0: the node is outside this face
    const double xm = b - s * dist;    // the mirror point x_b - d n
    const std::int64_t k0 = first_inner_layer(g, f);
    const double xk0 = g.coord(a, k0);
    const double s0 = s * (b - xk0);  // >= 0, distance from the first interior node to the face
    std::array<double, 3> pb = p;
    pb[a] = b;
    const int id = face_ids[k];
    // The rule: Dirichlet u_g = 2 u_b - m, Neumann u_g = m + 2 q d, with m the mirror value.
    const double sm = f.type == BcType::dirichlet ? -1.0 : 1.0;
    data.push_back({id, pb, weight * (f.type == BcType::dirichlet ? 2.0 : 2.0 * dist)});
    auto node_term = [&](std::int64_t q, double w) {
      auto j = idx;
      j[a] = q;
      auto pj = p;
      pj[a] = g.coord(a, q);
      expand(k + 1, j, pj, weight * sm * w);
    };
    auto face_term = [&](double w) {  // w * u(x_b)
      if (f.type == BcType::dirichlet) {
        data.push_back({id, pb, weight * sm * w});
      } else {  // u(x_b) = u(x_k0) + q s0
        node_term(k0, w);
        data.push_back({id, pb, weight * sm * w * s0});
      }
    };
    if (mirror == Mirror::nearest) {
      node_term(nearest_mirror_layer(g, f, xg), 1.0);
      return;
    }
    if (s * (xm - xk0) > 1e-12 * h && s0 > 1e-12 * h) {
      const double theta = s * (xm - xk0) / s0;  // 0 at the node, 1 at the face
      face_term(theta);
      node_term(k0, 1.0 - theta);
      return;
    }
    const double q = (xm - lo) / h - double(first);  // exact: an integer off a value of the same size
    std::int64_t ql = std::int64_t(std::floor(q + 1e-12));
    double fr = q - double(ql);
    if (fr < 1e-12) {
      node_term(ql, 1.0);
    } else {
      node_term(ql, 1.0 - fr);
      node_term(ql + 1, fr);
    }
  }
};

}  // namespace

std::int64_t first_inner_layer(const Grid& g, const Face& f) {
  const int a = f.axis;
  const double b = f.position, h = g.spacing[a], lo = g.lo[a];
  return (f.sign > 0 ? std::int64_t(std::floor((b - lo) / h + 1e-9)) : std::int64_t(std::ceil((b - lo) / h - 1e-9))) -
         g.first[a];
}

bool within_omega_box(const Grid& g, const DomainSpec& ds, const Face& f) {
  const double tol = 1e-9 * g.spacing[f.axis];
  return f.position >= ds.omega_lo[f.axis] - tol && f.position <= ds.omega_hi[f.axis] + tol;
}

std::int64_t nearest_mirror_layer(const Grid& g, const Face& f, double xg) {
  const int a = f.axis, s = f.sign;
  const double b = f.position, h = g.spacing[a];
  const double dist = s * (xg - b);  // > 0: the node is outside this face
  const double xm = b - s * dist;    // the mirror point x_b - d n
  const std::int64_t q = std::llround((xm - g.lo[a]) / h) - g.first[a];
  return s * (g.coord(a, q) - b) > 1e-9 * h ? first_inner_layer(g, f) : q;
}

Constraints::Constraints(const Grid& g, const DomainSpec& ds, const Domain& d, BoundarySpec spec, double delta,
                         double nu, int threads)
    : g_(g), threads_(resolve_threads(threads)), delta_(delta), nu_(nu), spec_(std::move(spec)), gap_(d.gap) {
  const std::vector<std::int64_t>& gamma = d.gamma;
  StencilMaps::Flat flat;
  dptr_.push_back(0);
  if (spec_.volume) {
    volume_.emplace(*spec_.volume, g, delta, nu, threads);
    vol_.assign(std::size_t(g.padded_size()), 0.0);
    time_dep_ = volume_->depends_on_time();
    flat.ptr.assign(gamma.size() + 1, 0);
    c_.assign(gamma.size(), 0.0);
    dptr_.clear();
    finish(gamma, flat);
    return;
  }
  std::vector<int> cut_base, cut_volume;
  for (const auto& f : spec_.outer) faces_.push_back(f);
  for (const auto& list : spec_.cutout_faces) {
    cut_base.push_back(int(faces_.size()));
    for (const auto& f : list) faces_.push_back(f);
  }
  for (std::size_t c = 0; c < ds.cutouts.size(); ++c) {  // a cutout volume constraint: a pseudo-face g(x,t)
    cut_volume.push_back(-1);
    if (c < spec_.cutout_volume.size() && spec_.cutout_volume[c]) {
      cut_volume.back() = int(faces_.size());
      Face f;
      f.name = "volume";
      f.value = *spec_.cutout_volume[c];
      faces_.push_back(std::move(f));
    }
  }
  for (const auto& f : faces_) time_dep_ = time_dep_ || !f.value.independent_of("t");
  const std::int64_t px = g.padded_x();
  // One Gamma node's map: `emit(terms, data)` gets its Omega terms and boundary-data terms.
  auto build_node = [&](std::int64_t n, auto&& emit) {
    std::array<std::int64_t, 3> idx{n % px, (n / px) % g.cells[1], n / px / g.cells[1]};
    auto p = node_point(g, idx[0], idx[1], idx[2]);
    std::vector<const Face*> crossed;
    std::vector<int> ids, tied;
    for (int a = 0; a < g.dim; ++a) {
      double tol = 1e-9 * g.spacing[a];
      for (std::size_t fi = 0; fi < spec_.outer.size(); ++fi) {
        const Face& f = faces_[fi];
        if (f.axis == a && f.sign * (p[a] - f.position) > tol) {
          crossed.push_back(&faces_[fi]);
          ids.push_back(int(fi));
        }
      }
    }
    // The faces of the first cutout (with face conditions) holding q nearest to q; faces at the same distance
    // (within 1e-9 of the spacing) are tied, and the node takes the average of their mirror expansions, so that
    // symmetric geometry gives symmetric maps. `also`: the cutout must hold this point too.
    auto nearest_cutout_faces = [&](const std::array<double, 3>& q, const std::array<double, 3>* also) {
      std::vector<int> out;
      for (std::size_t c = 0; c < ds.cutouts.size() && out.empty(); ++c) {
        if (cut_volume[c] >= 0 || !ds.cutouts[c].contains(q, g.dim) || (also && !ds.cutouts[c].contains(*also, g.dim)))
          continue;
        // A face outside the Omega box (beyond a symmetry plane the cutout crosses) is never mirrored through: the
        // plane's mirror comes first, and its twin inside carries the same condition (check_cutout_geometry).
        double best = 1e300;
        for (const Face& f : spec_.cutout_faces[c]) {
          const double dd = f.sign * (q[f.axis] - f.position);
          if (dd > 0 && within_omega_box(g, ds, f)) best = std::min(best, dd);
        }
        for (std::size_t fi = 0; fi < spec_.cutout_faces[c].size(); ++fi) {
          const Face& f = spec_.cutout_faces[c][fi];
          const double dd = f.sign * (q[f.axis] - f.position);
          if (dd > 0 && within_omega_box(g, ds, f) && dd <= best + 1e-9 * g.spacing[f.axis])
            out.push_back(cut_base[c] + int(fi));
        }
      }
      return out;
    };
    if (crossed.empty()) {
      for (std::size_t c = 0; c < ds.cutouts.size(); ++c)
        if (cut_volume[c] >= 0 && ds.cutouts[c].contains(p, g.dim)) {  // u = g(p, t): no Omega terms
          emit(std::vector<Term>{}, std::vector<Builder::D>{{cut_volume[c], p, 1.0}});
          return;
        }
      tied = nearest_cutout_faces(p, nullptr);
    } else if (!spec_.cutout_faces.empty()) {
      // Beyond a symmetry plane that a cutout crosses (the reader allows no other crossing): the node's image
      // through the faces is the cutout's own Gamma node and takes the cutout's nearest face next.
      std::array<double, 3> image = p;
      for (const Face* f : crossed) image[f->axis] = g.coord(f->axis, nearest_mirror_layer(g, *f, image[f->axis]));
      tied = nearest_cutout_faces(image, &p);
    }
    if (tied.size() == 1) {
      crossed.push_back(&faces_[std::size_t(tied[0])]);
      ids.push_back(tied[0]);
      tied.clear();
    }
    if (!tied.empty()) {  // average of the tied faces' expansions (after the crossed faces, if any)
      Builder all{g, d, spec_.mirror, crossed, ids, {}, {}};
      for (int id : tied) {
        std::vector<const Face*> one = crossed;
        std::vector<int> one_id = ids;
        one.push_back(&faces_[std::size_t(id)]);
        one_id.push_back(id);
        Builder b{g, d, spec_.mirror, one, one_id, {}, {}};
        b.expand(0, idx, p, 1.0 / double(tied.size()));
        for (const auto& t : b.nodes) {
          bool merged = false;
          for (auto& a : all.nodes)
            if (a.node == t.node) a.w += t.w, merged = true;
          if (!merged) all.nodes.push_back(t);
        }
        all.data.insert(all.data.end(), b.data.begin(), b.data.end());
      }
      emit(all.nodes, all.data);
      return;
    }
    if (crossed.empty())
      throw RuntimeError(fmt::format("no boundary condition covers the Gamma node at ({}, {}, {})", p[0], p[1], p[2]));
    Builder b{g, d, spec_.mirror, crossed, ids, {}, {}};
    b.expand(0, idx, p, 1.0);
    emit(b.nodes, b.data);
  };
  // Two passes, so that the flat arrays are allocated at their exact sizes (no push_back doubling).
  std::size_t n_terms = 0, n_data = 0;
  for (std::int64_t n : gamma)
    build_node(n, [&](const auto& terms, const auto& data) {
      n_terms += terms.size();
      n_data += data.size();
    });
  flat.ptr.reserve(gamma.size() + 1);
  dptr_.reserve(gamma.size() + 1);
  flat.idx.reserve(n_terms);
  flat.w.reserve(n_terms);
  data_.reserve(n_data);
  for (std::int64_t n : gamma)
    build_node(n, [&](const auto& terms, const auto& data) {
      for (const auto& t : terms) {
        flat.idx.push_back(t.node);
        flat.w.push_back(t.w);
      }
      flat.ptr.push_back(std::int64_t(flat.idx.size()));
      for (const auto& dt : data) data_.push_back({dt.face, dt.p, dt.coef});
      dptr_.push_back(std::int64_t(data_.size()));
    });
  c_.assign(gamma.size(), 0.0);
  finish(gamma, flat);
  if (!time_dep_) {  // the offsets are constants: evaluate them now and drop the boundary data (~40 B per Gamma node)
    set_time(0.0);
    std::vector<Data>().swap(data_);
    std::vector<std::int64_t>().swap(dptr_);
  }
}

Constraints::Constraints(const Grid& g, const Domain& d, ConstraintMaps maps, double delta, double nu, int threads)
    : g_(g), threads_(resolve_threads(threads)), delta_(delta), nu_(nu), gap_(d.gap) {
  if (maps.gamma != d.gamma) throw std::invalid_argument("Constraints: the maps' Gamma nodes are not the domain's");
  const std::size_t ng = maps.gamma.size();
  if (maps.ptr.size() != ng + 1 || maps.ptr.front() != 0 || std::size_t(maps.ptr.back()) != maps.idx.size() ||
      maps.idx.size() != maps.w.size())
    throw std::invalid_argument("Constraints: inconsistent term arrays (ptr, idx, w)");
  for (std::int64_t n : maps.idx)
    if (n < 0 || n >= g.padded_size() || d.kind[std::size_t(n)] != NodeKind::omega)
      throw std::invalid_argument("Constraints: a map term refers to a node outside Omega");
  faces_ = std::move(maps.faces);
  StencilMaps::Flat flat;
  flat.ptr = std::move(maps.ptr);
  flat.idx = std::move(maps.idx);
  flat.w = std::move(maps.w);
  if (maps.data.empty()) {
    if (maps.offsets.size() != ng) throw std::invalid_argument("Constraints: one offset per Gamma node expected");
    c_ = std::move(maps.offsets);
    evaluated_ = true;
    finish(std::move(maps.gamma), flat);
    return;
  }
  if (maps.data_ptr.size() != ng + 1 || maps.data_ptr.front() != 0 || std::size_t(maps.data_ptr.back()) != maps.data.size())
    throw std::invalid_argument("Constraints: inconsistent data arrays (data_ptr, data)");
  for (const auto& t : maps.data)
    if (t.face < 0 || std::size_t(t.face) >= faces_.size()) throw std::invalid_argument("Constraints: a data term's face is out of range");
  for (const auto& f : faces_) time_dep_ = time_dep_ || !f.value.independent_of("t");
  dptr_ = std::move(maps.data_ptr);
  data_.reserve(maps.data.size());
  for (const auto& t : maps.data) data_.push_back({t.face, t.point, t.coef});
  std::vector<ConstraintMaps::DataTerm>().swap(maps.data);
  c_.assign(ng, 0.0);
  finish(std::move(maps.gamma), flat);
  if (!time_dep_) {
    set_time(0.0);
    std::vector<Data>().swap(data_);
    std::vector<std::int64_t>().swap(dptr_);
  }
}

void Constraints::finish(std::vector<std::int64_t> gamma, const StencilMaps::Flat& flat) {
  maps_ = StencilMaps(g_, std::move(gamma), flat.ptr, flat.idx, flat.w);
  const auto& order = maps_.order();
  const std::size_t ng = order.size();
  if (c_.size() == ng) {
    std::vector<double> c(ng);
    for (std::size_t j = 0; j < ng; ++j) c[j] = c_[order[j]];
    c_ = std::move(c);
  }
  if (dptr_.size() == ng + 1) {
    std::vector<std::int64_t> ptr;
    std::vector<Data> data;
    ptr.reserve(ng + 1);
    data.reserve(data_.size());
    ptr.push_back(0);
    for (std::size_t j = 0; j < ng; ++j) {
      for (std::int64_t q = dptr_[order[j]]; q < dptr_[order[j] + 1]; ++q) data.push_back(data_[std::size_t(q)]);
      ptr.push_back(std::int64_t(data.size()));
    }
    dptr_ = std::move(ptr);
    data_ = std::move(data);
  }
  maps_.drop_order();
}

std::size_t Constraints::bytes() const {
  return maps_.bytes() + 8 * c_.size() + 8 * dptr_.size() + sizeof(Data) * data_.size();
}

std::size_t Constraints::bytes_of(const Grid& g, const ConstraintMaps& m) {
  return StencilMaps::encoded_bytes(g, m.gamma, m.ptr, m.idx, m.w) + 8 * m.gamma.size() +
         (m.data.empty() ? 0 : 8 * m.data_ptr.size() + sizeof(Data) * m.data.size());
}

void Constraints::set_time(double t) {
  if (evaluated_ && !time_dep_) return;
  evaluated_ = true;
  if (volume_) {
    const auto& gamma = maps_.gamma();
    volume_->evaluate_at(gamma, nullptr, t, vol_.data());
    for (std::size_t k = 0; k < gamma.size(); ++k) c_[k] = vol_[std::size_t(gamma[k])];
    return;
  }
  for (std::size_t k = 0; k < c_.size(); ++k) {
    double c = 0;
    for (std::int64_t q = dptr_[k]; q < dptr_[k + 1]; ++q) {
      const Data& dt = data_[std::size_t(q)];
      c += dt.coef * faces_[std::size_t(dt.face)].value({dt.p[0], dt.p[1], dt.p[2], 0.0, t, delta_, nu_});
    }
    c_[k] = c;
  }
}


std::int64_t mirror_reach_planes(const Grid& g, const DomainSpec& ds, const BoundarySpec& bs, double delta) {
  if (bs.volume) return 0;  // u = g on Gamma: no mirror values
  const int a = g.dim - 1;
  const double h = g.spacing[std::size_t(a)];
  // The farthest a Gamma node can sit beyond the face it mirrors through, along the slab axis; the mirror
  // map then reads nodes up to 2 dist + h away.
  double dist = ds.gamma_complement ? double(g.cells[std::size_t(a)]) * h : delta;
  for (std::size_t c = 0; c < ds.cutouts.size(); ++c) {
    if (c >= bs.cutout_faces.size() || bs.cutout_faces[c].empty()) continue;
    const auto& sh = ds.cutouts[c];
    if (sh.type == Shape::Type::box) dist = std::max(dist, sh.hi[std::size_t(a)] - sh.lo[std::size_t(a)]);
    if (sh.type == Shape::Type::cylinder && sh.axis == a) dist = std::max(dist, 2 * sh.half_length);
  }
  const std::int64_t planes = std::int64_t(std::ceil(2 * dist / h)) + 2;
  return std::min<std::int64_t>(planes, g.cells[std::size_t(a)]);
}

void Constraints::apply(double* u, double* also) const {
  maps_.apply(c_.data(), u, also, threads_);
  for (std::int64_t n : gap_) {
    u[n] = 0.0;
    if (also) also[n] = 0.0;
  }
}

void Constraints::apply_gamma(double* u) const { maps_.apply<double>(c_.data(), u, nullptr, threads_); }

void Constraints::apply(float* u) const {
  maps_.apply<float>(c_.data(), u, nullptr, threads_);
  for (std::int64_t n : gap_) u[n] = 0.0f;
}

void Constraints::apply_homogeneous(double* u) const {
  maps_.apply<double>(nullptr, u, nullptr, threads_);
  for (std::int64_t n : gap_) u[n] = 0.0;
}

void Constraints::apply_homogeneous(float* u) const {
  maps_.apply<float>(nullptr, u, nullptr, threads_);
  for (std::int64_t n : gap_) u[n] = 0.0f;
}

}  // namespace horizon::engine
