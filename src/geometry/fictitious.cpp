// Builds the fictitious-node maps of App. A on arbitrary shapes: reflections, mirror interpolation, fallbacks, region data.
#include "horizon/geometry/fictitious.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <exception>

#include "horizon/core/errors.hpp"
#include "horizon/engine/fft.hpp"
#include "horizon/engine/node_function.hpp"
#include "horizon/geometry/classify.hpp"

namespace horizon::geometry {

using engine::BcType;
using engine::ConstraintMaps;
using engine::Domain;

using engine::NodeKind;

const std::vector<std::string>& boundary_variables() {
  static const std::vector<std::string> v = [] {
    std::vector<std::string> r = engine::node_variables();
    r.insert(r.end(), {"nx", "ny", "nz"});
    return r;
  }();
  return v;
}

const std::vector<std::string>& where_variables() {
  static const std::vector<std::string> v{"x", "y", "z"};
  return v;
}

namespace {

using Index = std::array<std::int64_t, 3>;

struct Term {
  std::int64_t node;
  double w;
};

struct DataT {
  int region;
  Vec3 point, normal;
  double coef;
};

struct Uncovered {
  std::size_t nodes = 0;
  Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  Vec3 example{0, 0, 0};
  Vec3 node{0, 0, 0};  // the Gamma node whose boundary point is `example`
  std::string piece;
};

// Per-thread builder of one Gamma node's map at a time.
class NodeBuilder {
 public:
  NodeBuilder(const Grid& g, const Domain& d, const Shape& omega, const std::vector<BoundaryRegion>& regions,
              const MirrorOptions& opt, double delta)
      : g_(g), d_(d), omega_(omega), regions_(regions), opt_(opt), tol_(grid_tolerances(g, opt.average_ties)) {
    for (const auto& r : regions)
      if (r.where) where_.push_back(*r.where);
      else where_.emplace_back("1", where_variables());
    hmax_ = g.spacing[0];
    for (int a = 1; a < g.dim; ++a) hmax_ = std::max(hmax_, g.spacing[a]);
    search_radius_ = int(std::ceil(delta / hmax_)) + 2;
    region_hits_.assign(regions.size(), 0);
  }

  // Builds the map of Gamma node n (padded index) into terms/data; boundary points that no region covers are
  // counted in `uncovered` (the caller reports them).
  void build(std::int64_t n) {
    terms.clear();
    data.clear();
    node_regions_.clear();
    node_uncovered_ = false;
    const std::int64_t px = g_.padded_x();
    Index idx{n % px, (n / px) % g_.cells[1], n / px / g_.cells[1]};
    node_x_ = grid_point(g_, idx[0], idx[1], idx[2]);
    reflect_at(node_x_, &idx, 1.0, 0, true);
    if (node_uncovered_) ++uncovered.nodes;
    for (int r : node_regions_) ++region_hits_[std::size_t(r)];
  }

  std::vector<Term> terms;
  std::vector<DataT> data;
  MapStats stats;
  Uncovered uncovered;
  const std::vector<std::size_t>& region_hits() const { return region_hits_; }
  /// The region of the last built node's first boundary point (-1: none).
  int first_region() const { return node_regions_.empty() ? -1 : node_regions_[0]; }

 private:
  bool is_omega(const Index& idx) const {
    for (int a = 0; a < 3; ++a)
      if (idx[a] < 0 || idx[a] >= g_.cells[a]) return false;
    return d_.kind[std::size_t(g_.padded_index(idx[0], idx[1], idx[2]))] == NodeKind::omega;
  }

  void add_term(const Index& idx, double w) {
    const std::int64_t n = g_.padded_index(idx[0], idx[1], idx[2]);
    for (auto& t : terms)
      if (t.node == n) {
        t.w += w;
        return;
      }
    terms.push_back({n, w});
  }

  int match(const Reflection& r) {
    for (std::size_t k = 0; k < regions_.size(); ++k) {
      const auto& reg = regions_[k];
      if (!reg.on.empty() && !piece_matches(reg.on, r.owner, r.face)) continue;
      if (reg.where && where_[k]({r.point[0], r.point[1], r.point[2]}) == 0.0) continue;
      return int(k);
    }
    return -1;
  }

  void push_data(int region, const Vec3& p, const Vec3& n, double coef) { data.push_back({region, p, n, coef}); }

  // u at node idx (a grid node): an Omega term, or the node is outside Omega and is reflected again.
  void expand_node(const Index& idx, double weight, int depth) {
    for (int a = 0; a < 3; ++a)
      if (idx[a] < 0 || idx[a] >= g_.cells[a])
        throw InputError(fmt::format("fictitious node: the mirror point (node index {} on axis {}) lies outside the "
                                     "grid", idx[a], a));
    if (is_omega(idx)) {
      add_term(idx, weight);
      return;
    }
    ++stats.sequential;
    Index j = idx;
    reflect_at(grid_point(g_, idx[0], idx[1], idx[2]), &j, weight, depth + 1, false);
  }

  // The reflections of point p outside Omega (idx: its node index when p is a grid node).
  void reflect_at(const Vec3& p, const Index* idx, double weight, int depth, bool top) {
    if (depth >= opt_.max_reflections)
      throw InputError(fmt::format("fictitious node: after {} reflections the image ({}, {}, {}) is still outside "
                                   "Omega (Omega thinner than the horizon there?)",
                                   depth, p[0], p[1], p[2]));
    std::vector<Reflection> refl;
    omega_.reflect(p, false, tol_, 1.0, refl);
    if (top && refl.size() > 1) ++stats.tied_nodes;
    for (const Reflection& r : refl) {
      ++stats.reflections;
      const int region = match(r);
      if (region < 0) {
        node_uncovered_ = true;
        for (int a = 0; a < 3; ++a) {
          uncovered.lo[a] = std::min(uncovered.lo[a], r.point[a]);
          uncovered.hi[a] = std::max(uncovered.hi[a], r.point[a]);
        }
        if (uncovered.piece.empty() && uncovered.nodes == 0) {
          uncovered.example = r.point;
          uncovered.node = node_x_;
          uncovered.piece = piece_name(r.owner, r.face);
          if (uncovered.piece.empty()) uncovered.piece = "(unnamed)";
        }
        continue;
      }
      if (std::find(node_regions_.begin(), node_regions_.end(), region) == node_regions_.end())
        node_regions_.push_back(region);
      const double w = weight * r.weight;
      if (r.axis >= 0 && idx) face_rule(*idx, p, r, region, w, depth);
      else mirror(p, r, region, w, depth);
    }
  }

  // Today's Constraints 1D rule through the plane x_axis = b (Builder::expand in constraints.cpp), step for step.
  void face_rule(const Index& idx, const Vec3& p, const Reflection& r, int region, double weight, int depth) {
    if (r.distance <= tol_.face) {  // a node on the face up to rounding (inside a cutout by 1e-17): general rule
      mirror(p, r, region, weight, depth);
      return;
    }
    const BcType type = regions_[std::size_t(region)].type;
    const int a = r.axis, s = r.sign;
    const double b = r.point[a], h = g_.spacing[a], lo = g_.lo[a];
    const std::int64_t first = g_.first[a];
    const double xg = p[a];
    const double dist = s * (xg - b);
    const double xm = b - s * dist;
    std::int64_t k0 = (s > 0 ? std::int64_t(std::floor((b - lo) / h + 1e-9)) : std::int64_t(std::ceil((b - lo) / h - 1e-9))) - first;
    const double xk0 = g_.coord(a, k0);
    const double s0 = s * (b - xk0);
    Vec3 pb = p;
    pb[a] = b;
    const double sm = type == BcType::dirichlet ? -1.0 : 1.0;
    push_data(region, pb, r.normal, weight * (type == BcType::dirichlet ? 2.0 : 2.0 * dist));
    auto node_term = [&](std::int64_t q, double w) {
      Index j = idx;
      j[a] = q;
      expand_node(j, weight * sm * w, depth);
    };
    auto face_term = [&](double w) {
      if (type == BcType::dirichlet) {
        push_data(region, pb, r.normal, weight * sm * w);
      } else {
        node_term(k0, w);
        push_data(region, pb, r.normal, weight * sm * w * s0);
      }
    };
    if (opt_.mirror == engine::Mirror::nearest) {
      std::int64_t q = std::llround((xm - lo) / h) - first;
      if (s * (g_.coord(a, q) - b) > 1e-9 * h) q = k0;
      node_term(q, 1.0);
      return;
    }
    if (s * (xm - xk0) > 1e-12 * h && s0 > 1e-12 * h) {
      const double theta = s * (xm - xk0) / s0;
      ++stats.fallback_boundary;
      face_term(theta);
      node_term(k0, 1.0 - theta);
      return;
    }
    const double q = (xm - lo) / h - double(first);
    std::int64_t ql = std::int64_t(std::floor(q + 1e-12));
    double fr = q - double(ql);
    if (fr < 1e-12) {
      node_term(ql, 1.0);
    } else {
      node_term(ql, 1.0 - fr);
      node_term(ql + 1, fr);
    }
  }

  // Multilinear stencil of point x: corners with nonzero weight. Fractions within 1e-10 of a node line snap to it,
  // the others (MirrorOptions::quantize) to the nearest multiple of 2^-32 (2.3e-10 of a cell).
  struct Corner {
    Index idx;
    double w;
  };
  void stencil(const Vec3& x, std::vector<Corner>& out) const {
    out.clear();
    Index base{0, 0, 0};
    double f[3] = {0, 0, 0};
    for (int a = 0; a < g_.dim; ++a) {
      const double q = (x[a] - g_.lo[a]) / g_.spacing[a] - double(g_.first[a]);
      double i0 = std::floor(q);
      double fr = q - i0;
      if (fr < 1e-10) fr = 0;
      if (fr > 1 - 1e-10) {
        fr = 0;
        i0 += 1;
      }
      base[a] = std::int64_t(i0);
      f[a] = opt_.quantize ? engine::quantize_fraction(fr) : fr;  // 2^-32 steps: the map compacts (StencilMaps)
    }
    const int corners = 1 << g_.dim;
    for (int c = 0; c < corners; ++c) {
      double w = 1;
      Index idx = base;
      for (int a = 0; a < g_.dim; ++a) {
        const bool up = (c >> a) & 1;
        w *= up ? f[a] : 1 - f[a];
        idx[a] += up;
      }
      if (w != 0) out.push_back({idx, w});
    }
  }

  // Tensor-product 3-point Lagrange interpolation around the nearest node (offsets t in [-1/2, 1/2] per axis,
  // multiples of 2^-32).
  void quadratic_stencil(const Vec3& x, std::vector<Corner>& out) const {
    out.clear();
    Index c{0, 0, 0};
    double w[3][3] = {{0, 1, 0}, {0, 1, 0}, {0, 1, 0}};
    for (int a = 0; a < g_.dim; ++a) {
      const double q = (x[a] - g_.lo[a]) / g_.spacing[a] - double(g_.first[a]);
      const double r = std::nearbyint(q);
      double t = q - r;
      if (std::abs(t) < 1e-10) t = 0;
      if (opt_.quantize) t = engine::quantize_fraction(t);
      c[a] = std::int64_t(r);
      engine::lagrange3(t, w[a]);
    }
    const int n = g_.dim == 1 ? 3 : g_.dim == 2 ? 9 : 27;
    for (int k = 0; k < n; ++k) {
      Index idx = c;
      double wt = 1;
      int kk = k;
      for (int a = 0; a < g_.dim; ++a) {
        const int o = kk % 3;
        kk /= 3;
        idx[a] += o - 1;
        wt *= w[a][o];
      }
      if (wt != 0) out.push_back({idx, wt});
    }
  }

  bool stencil_in_omega(const std::vector<Corner>& st) const {
    for (const auto& c : st)
      if (!is_omega(c.idx)) return false;
    return true;
  }

  // The Omega node nearest to x (Euclidean), searching cubes of growing radius around the nearest grid node.
  bool nearest_omega(const Vec3& x, Index& best) const {
    Index c{0, 0, 0};
    for (int a = 0; a < g_.dim; ++a) c[a] = std::llround((x[a] - g_.lo[a]) / g_.spacing[a] - double(g_.first[a]));
    if (is_omega(c)) {
      best = c;
      return true;
    }
    double bd = 1e300;
    bool found = false;
    for (int rad = 1; rad <= search_radius_; ++rad) {
      const std::int64_t r = rad;
      Index lo{c[0] - r, g_.dim > 1 ? c[1] - r : 0, g_.dim > 2 ? c[2] - r : 0};
      Index hi{c[0] + r, g_.dim > 1 ? c[1] + r : 0, g_.dim > 2 ? c[2] + r : 0};
      for (std::int64_t l = lo[2]; l <= hi[2]; ++l)
        for (std::int64_t j = lo[1]; j <= hi[1]; ++j)
          for (std::int64_t i = lo[0]; i <= hi[0]; ++i) {
            Index q{i, j, l};
            if (!is_omega(q)) continue;
            Vec3 y = grid_point(g_, i, j, l);
            double dd = norm(y - x);
            if (dd < bd) {
              bd = dd;
              best = q;
              found = true;
            }
          }
      // Every node beyond this cube is farther than rad * h_min from x's nearest node.
      if (found && bd <= (double(rad) - 0.5) * std::min(g_.spacing[0], g_.dim > 1 ? g_.spacing[1] : 1e300)) break;
    }
    return found;
  }

  // The general mirror through reflection r (not an axis-aligned face rule): data term, then u(x_m).
  void mirror(const Vec3& p, const Reflection& r, int region, double weight, int depth) {
    (void)p;
    const BcType type = regions_[std::size_t(region)].type;
    const double d = r.distance;
    push_data(region, r.point, r.normal, weight * (type == BcType::dirichlet ? 2.0 : 2.0 * d));
    const double sw = weight * (type == BcType::dirichlet ? -1.0 : 1.0);
    Vec3 xm = r.point;
    for (int a = 0; a < g_.dim; ++a) xm[a] = r.point[a] - d * r.normal[a];
    if (opt_.mirror == engine::Mirror::nearest) {
      // As for the interpolating mirror, an image within rounding of the boundary (d <= tol: a grid node on the
      // boundary that the classification put outside) is not reflected again: it takes its nearest Omega node.
      if (d > tol_.face && !omega_.contains(xm, tol_.face)) {
        ++stats.sequential;
        reflect_at(xm, nullptr, sw, depth + 1, false);
        return;
      }
      Index q;
      if (nearest_omega(xm, q)) {
        add_term(q, sw);
        return;
      }
      throw_no_omega(xm);
    }
    std::vector<Corner> st;
    if (type == BcType::neumann && opt_.neumann_quadratic) {
      quadratic_stencil(xm, st);
      if (stencil_in_omega(st)) {
        for (const auto& c : st) add_term(c.idx, sw * c.w);
        ++stats.quadratic;
        return;
      }
      if ((d <= tol_.face || omega_.contains(xm, tol_.face)) && neumann_quadratic_normal(r, region, sw)) return;
    }
    stencil(xm, st);
    if (stencil_in_omega(st)) {
      for (const auto& c : st) add_term(c.idx, sw * c.w);
      return;
    }
    if (d > tol_.face && !omega_.contains(xm, tol_.face)) {  // the image is still outside Omega: reflect it again
      ++stats.sequential;
      reflect_at(xm, nullptr, sw, depth + 1, false);
      return;
    }
    // Inside, near the boundary: the boundary value enters along the normal.
    double L = 0;
    if (find_along_normal(r, st, L)) {
      ++stats.fallback_boundary;
      if (type == BcType::dirichlet) {
        for (const auto& c : st) add_term(c.idx, sw * (d / L) * c.w);
        push_data(region, r.point, r.normal, sw * (1.0 - d / L));
      } else {
        for (const auto& c : st) add_term(c.idx, sw * c.w);
        push_data(region, r.point, r.normal, sw * (L - d));
      }
      return;
    }
    std::vector<Term> fit;
    if (linear_fit(xm, fit)) {
      ++stats.fallback_fit;
      for (const auto& t : fit) add_term_padded(t.node, sw * t.w);
      return;
    }
    ++stats.fallback_nearest;
    Index q;
    if (!nearest_omega(xm, q)) throw_no_omega(xm);
    add_term(q, sw);
  }

  void add_term_padded(std::int64_t n, double w) {
    for (auto& t : terms)
      if (t.node == n) {
        t.w += w;
        return;
      }
    terms.push_back({n, w});
  }

  // Least-squares linear fit u ~ a + b . (x - x_m) over the Omega nodes of the 4^dim (then 6^dim) nodes around x_m:
  // weights of a = u(x_m). Exact for linear fields, O(h^2) for smooth ones; used where neither the cell of x_m nor
  // the normal ray reaches a stencil in Omega (near convex corners).
  bool linear_fit(const Vec3& xm, std::vector<Term>& out) const {
    const int n = g_.dim + 1;
    for (int rad = 2; rad <= 3; ++rad) {
      Index base{0, 0, 0};
      for (int a = 0; a < g_.dim; ++a)
        base[a] = std::int64_t(std::floor((xm[a] - g_.lo[a]) / g_.spacing[a] - double(g_.first[a])));
      std::vector<Index> pts;
      std::vector<std::array<double, 4>> rows;
      const std::int64_t r = rad;
      for (std::int64_t l = g_.dim > 2 ? base[2] - r + 1 : 0; l <= (g_.dim > 2 ? base[2] + r : 0); ++l)
        for (std::int64_t j = g_.dim > 1 ? base[1] - r + 1 : 0; j <= (g_.dim > 1 ? base[1] + r : 0); ++j)
          for (std::int64_t i = base[0] - r + 1; i <= base[0] + r; ++i) {
            Index q{i, j, l};
            if (!is_omega(q)) continue;
            Vec3 y = grid_point(g_, i, j, l);
            std::array<double, 4> row{1, 0, 0, 0};
            for (int a = 0; a < g_.dim; ++a) row[std::size_t(a + 1)] = (y[a] - xm[a]) / g_.spacing[a];
            pts.push_back(q);
            rows.push_back(row);
          }
      if (int(pts.size()) < n + 1) continue;
      // Normal equations M c = e_0, M = A^T A (n x n); weights w_j = (A M^{-1} e_0)_j.
      double M[4][5] = {};
      for (const auto& row : rows)
        for (int a = 0; a < n; ++a)
          for (int b = 0; b < n; ++b) M[a][b] += row[std::size_t(a)] * row[std::size_t(b)];
      for (int a = 0; a < n; ++a) M[a][n] = a == 0 ? 1.0 : 0.0;
      bool ok = true;
      for (int c = 0; c < n && ok; ++c) {
        int piv = c;
        for (int r2 = c + 1; r2 < n; ++r2)
          if (std::abs(M[r2][c]) > std::abs(M[piv][c])) piv = r2;
        if (std::abs(M[piv][c]) < 1e-8 * double(rows.size())) ok = false;
        if (!ok) break;
        for (int k = 0; k <= n; ++k) std::swap(M[c][k], M[piv][k]);
        for (int r2 = 0; r2 < n; ++r2)
          if (r2 != c) {
            const double f = M[r2][c] / M[c][c];
            for (int k = 0; k <= n; ++k) M[r2][k] -= f * M[c][k];
          }
      }
      if (!ok) continue;
      double coef[4] = {0, 0, 0, 0};
      for (int a = 0; a < n; ++a) coef[a] = M[a][n] / M[a][a];
      out.clear();
      for (std::size_t k = 0; k < pts.size(); ++k) {
        double w = 0;
        for (int a = 0; a < n; ++a) w += rows[k][std::size_t(a)] * coef[a];
        out.push_back({g_.padded_index(pts[k][0], pts[k][1], pts[k][2]), w});
      }
      return true;
    }
    return false;
  }

  [[noreturn]] void throw_no_omega(const Vec3& x) const {
    throw InputError(fmt::format("fictitious node: no Omega node near the mirror point ({}, {}, {})", x[0], x[1], x[2]));
  }

  // Neumann near the boundary, third order: along the inward normal P(s) = u(x_b - s n) is fitted by a quadratic
  // with P'(0) = -q through P(L1) = u1, P(L2) = u2 (u1, u2 by quadratic interpolation, stencils in Omega,
  // L1 >= d the first such distance on a h/4 scan, L2 = L1 + h), and u(x_m) = P(d):
  //   P(d) = u1 + q (L1 - d) - (L1^2 - d^2) (u1 - u2 + q (L1 - L2)) / (L1^2 - L2^2).
  bool neumann_quadratic_normal(const Reflection& r, int region, double sw) {
    const double d = r.distance;
    double hmin = g_.spacing[0];
    for (int a = 1; a < g_.dim; ++a) hmin = std::min(hmin, g_.spacing[a]);
    std::vector<Corner> s1, s2;
    auto at = [&](double s, std::vector<Corner>& st) {
      Vec3 x = r.point;
      for (int a = 0; a < g_.dim; ++a) x[a] = r.point[a] - s * r.normal[a];
      quadratic_stencil(x, st);
      return stencil_in_omega(st);
    };
    const double smax = d + 4.0 * std::sqrt(double(g_.dim)) * hmax_;
    double L1 = -1;
    for (double s = d; s <= smax; s += 0.25 * hmin)
      if (at(s, s1)) {
        L1 = s;
        break;
      }
    if (L1 < 0) return false;
    double L2 = -1;
    for (double s = L1 + hmin; s <= L1 + 3 * hmin; s += 0.25 * hmin)
      if (at(s, s2)) {
        L2 = s;
        break;
      }
    if (L2 < 0) return false;
    const double den = L1 * L1 - L2 * L2, f = (L1 * L1 - d * d) / den;
    const double c1 = 1 - f, c2 = f, cq = (L1 - d) - f * (L1 - L2);
    // s2 after s1, not merged node by node where they overlap: two stencils that StencilMaps keeps compact.
    for (const auto& c : s1) add_term(c.idx, sw * c1 * c.w);
    for (const auto& c : s2) terms.push_back({g_.padded_index(c.idx[0], c.idx[1], c.idx[2]), sw * c2 * c.w});
    push_data(region, r.point, r.normal, sw * cq);
    ++stats.fallback_boundary;
    return true;
  }

  // The first crossing s > d of the ray x_b - s n with a grid line/plane whose stencil lies in Omega.
  bool find_along_normal(const Reflection& r, std::vector<Corner>& st, double& L) const {
    const double d = r.distance, smax = d + 3.0 * std::sqrt(double(g_.dim)) * hmax_;
    std::vector<double> cross;
    for (int a = 0; a < g_.dim; ++a) {
      const double na = r.normal[a];
      if (std::abs(na) < 1e-12) continue;
      const double h = g_.spacing[a], o = g_.lo[a] + double(g_.first[a]) * h;
      // x_a(s) = xb_a - s n_a runs from x_a(d) to x_a(smax); node lines o + k h in between.
      const double x0 = r.point[a] - d * na, x1 = r.point[a] - smax * na;
      const double kmin = std::ceil((std::min(x0, x1) - o) / h), kmax = std::floor((std::max(x0, x1) - o) / h);
      for (double k = kmin; k <= kmax; ++k) {
        const double s = (r.point[a] - (o + k * h)) / na;
        if (s > d * (1 + 1e-12) && s <= smax) cross.push_back(s);
      }
    }
    std::sort(cross.begin(), cross.end());
    for (double s : cross) {
      Vec3 xf = r.point;
      for (int a = 0; a < g_.dim; ++a) xf[a] = r.point[a] - s * r.normal[a];
      stencil(xf, st);
      if (stencil_in_omega(st)) {
        L = s;
        return true;
      }
    }
    return false;
  }

  const Grid& g_;
  const Domain& d_;
  const Shape& omega_;
  const std::vector<BoundaryRegion>& regions_;
  const MirrorOptions& opt_;
  Tolerances tol_;
  std::vector<Expression> where_;
  double hmax_ = 1;
  int search_radius_ = 3;
  std::vector<std::size_t> region_hits_;
  std::vector<int> node_regions_;
  Vec3 node_x_{0, 0, 0};
  bool node_uncovered_ = false;
};

struct Chunk {
  std::vector<std::int64_t> nterms, ndata;  // per Gamma node
  std::vector<Term> terms;
  std::vector<DataT> data;
  MapStats stats;
  Uncovered uncovered;
  std::vector<std::size_t> hits;
  std::vector<std::uint16_t> region;  // per Gamma node: 1 + its first region (0: none)
};

}  // namespace

ConstraintMaps build_constraint_maps(const Grid& g, const Domain& d, const Shape& omega,
                                     const std::vector<BoundaryRegion>& regions, double delta, double nu,
                                     const MirrorOptions& opt, int threads, MapStats* stats_out,
                                     std::vector<std::uint16_t>* region_of) {
  if (regions.empty()) throw InputError("boundary: no boundary condition given for the boundary of Omega");
  // Values: which depend on t, which on the normal.
  bool time_dep = false;
  std::vector<char> uses_n(regions.size(), 0), uses_t(regions.size(), 0);
  for (std::size_t k = 0; k < regions.size(); ++k) {
    const auto& v = regions[k].value;
    uses_t[k] = !v.independent_of("t");
    uses_n[k] = !v.independent_of("nx") || !v.independent_of("ny") || !v.independent_of("nz");
    if (uses_t[k] && uses_n[k])
      throw InputError(fmt::format("{}.value: '{}' uses the normal (nx, ny, nz) and t; a value may use the normal only "
                                   "when it does not depend on t",
                                   regions[k].label, v.text()));
  }
  {  // every `on` must name a primitive or one of its faces
    std::vector<const Shape*> prims;
    omega.primitives(prims);
    for (const auto& r : regions) {
      if (r.on.empty()) continue;
      bool found = false;
      std::vector<std::string> names;
      for (const Shape* p : prims) {
        if (!p->name().empty()) names.push_back(p->name());
        for (int f = 0; f < p->face_count(); ++f) {
          found = found || piece_matches(r.on, p, f);
          std::string n = piece_name(p, f);
          if (!n.empty() && n != p->name()) names.push_back(n);
        }
      }
      if (!found) {
        std::sort(names.begin(), names.end());
        names.erase(std::unique(names.begin(), names.end()), names.end());
        std::string list;
        for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
        throw InputError(fmt::format("{}: on: '{}' names no primitive or face of the domain (names: {})", r.label, r.on,
                                     list.empty() ? std::string("none; give the shapes a name") : list));
      }
    }
  }
  const int nt = engine::resolve_threads(threads);
  const std::size_t ng = d.gamma.size();
  std::vector<Chunk> chunks(static_cast<std::size_t>(nt));
  std::vector<std::exception_ptr> errors(static_cast<std::size_t>(nt));
#pragma omp parallel num_threads(nt)
  {
    const int t = omp_get_thread_num();
    Chunk& ch = chunks[std::size_t(t)];
    try {
      NodeBuilder b(g, d, omega, regions, opt, delta);
      const std::size_t k0 = ng * std::size_t(t) / std::size_t(nt), k1 = ng * std::size_t(t + 1) / std::size_t(nt);
      ch.nterms.reserve(k1 - k0);
      ch.ndata.reserve(k1 - k0);
      for (std::size_t k = k0; k < k1; ++k) {
        b.build(d.gamma[k]);
        ch.nterms.push_back(std::int64_t(b.terms.size()));
        if (region_of) ch.region.push_back(std::uint16_t(b.first_region() + 1));
        ch.ndata.push_back(std::int64_t(b.data.size()));
        ch.terms.insert(ch.terms.end(), b.terms.begin(), b.terms.end());
        ch.data.insert(ch.data.end(), b.data.begin(), b.data.end());
      }
      ch.stats = b.stats;
      ch.uncovered = b.uncovered;
      ch.hits = b.region_hits();
    } catch (...) {
      errors[std::size_t(t)] = std::current_exception();
    }
  }
  for (auto& e : errors)
    if (e) std::rethrow_exception(e);

  // Coverage checks.
  MapStats st;
  st.gamma = ng;
  st.region_nodes.assign(regions.size(), 0);
  Uncovered unc;
  for (const auto& ch : chunks) {
    st.reflections += ch.stats.reflections;
    st.tied_nodes += ch.stats.tied_nodes;
    st.sequential += ch.stats.sequential;
    st.fallback_boundary += ch.stats.fallback_boundary;
    st.fallback_fit += ch.stats.fallback_fit;
    st.quadratic += ch.stats.quadratic;
    st.fallback_nearest += ch.stats.fallback_nearest;
    for (std::size_t k = 0; k < regions.size(); ++k) st.region_nodes[k] += ch.hits[k];
    if (ch.uncovered.nodes && unc.nodes == 0) {
      unc.example = ch.uncovered.example;
      unc.node = ch.uncovered.node;
      unc.piece = ch.uncovered.piece;
    }
    unc.nodes += ch.uncovered.nodes;
    for (int a = 0; a < 3; ++a) {
      unc.lo[a] = std::min(unc.lo[a], ch.uncovered.lo[a]);
      unc.hi[a] = std::max(unc.hi[a], ch.uncovered.hi[a]);
    }
  }
  if (unc.nodes) {
    std::string box;
    static const char* axes = "xyz";
    for (int a = 0; a < g.dim; ++a) box += fmt::format("{}{} in [{:.6g}, {:.6g}]", a ? ", " : "", axes[a], unc.lo[a], unc.hi[a]);
    auto pt = [&](const Vec3& p) {
      return fmt::format("({})", fmt::join(std::vector<double>(p.begin(), p.begin() + g.dim), ", "));
    };
    throw InputError(fmt::format("boundary: {} of {} Gamma nodes have boundary points that no boundary region covers "
                                 "(boundary points with {}; e.g. the Gamma node at {}, boundary point {} on piece "
                                 "'{}'); add a region or boundary.surface",
                                 unc.nodes, ng, box, pt(unc.node), pt(unc.example), unc.piece));
  }
  for (std::size_t k = 0; k < regions.size(); ++k)
    if (st.region_nodes[k] == 0)
      throw InputError(fmt::format("{}: covers no Gamma node (its {} matches none of the boundary points of the "
                                   "Gamma nodes; earlier regions may take them first)",
                                   regions[k].label,
                                   regions[k].where ? (regions[k].on.empty() ? "where" : "on/where") : "on"));
  for (std::size_t k = 0; k < regions.size(); ++k) time_dep = time_dep || (uses_t[k] && st.region_nodes[k] > 0);

  // Flatten.
  ConstraintMaps m;
  m.gamma = d.gamma;
  std::size_t n_terms = 0, n_data = 0;
  for (const auto& ch : chunks) {
    n_terms += ch.terms.size();
    n_data += ch.data.size();
  }
  m.ptr.reserve(ng + 1);
  m.idx.reserve(n_terms);
  m.w.reserve(n_terms);
  m.ptr.push_back(0);
  for (auto& ch : chunks) {
    std::size_t q = 0;
    for (std::int64_t c : ch.nterms) {
      for (std::int64_t i = 0; i < c; ++i, ++q) {
        m.idx.push_back(ch.terms[q].node);
        m.w.push_back(ch.terms[q].w);
      }
      m.ptr.push_back(std::int64_t(m.idx.size()));
    }
    std::vector<Term>().swap(ch.terms);
  }
  // Data: constant offsets, or terms evaluated by Constraints::set_time.
  auto value_at = [&](const Expression& e, const DataT& t, double time) {
    return e({t.point[0], t.point[1], t.point[2], 0.0, time, delta, nu, t.normal[0], t.normal[1], t.normal[2]});
  };
  std::vector<Expression> values;
  for (const auto& r : regions) values.push_back(r.value);
  if (!time_dep) {
    m.offsets.reserve(ng);
    for (const auto& ch : chunks) {
      std::size_t q = 0;
      for (std::int64_t c : ch.ndata) {
        double off = 0;
        for (std::int64_t i = 0; i < c; ++i, ++q) {
          const DataT& t = ch.data[q];
          const double v = value_at(values[std::size_t(t.region)], t, 0.0);
          if (!std::isfinite(v))
            throw InputError(fmt::format("{}.value: '{}' is not finite at the boundary point ({:.6g}, {:.6g}, {:.6g}): {}",
                                         regions[std::size_t(t.region)].label,
                                         regions[std::size_t(t.region)].value.text(), t.point[0], t.point[1],
                                         t.point[2], v));
          off += t.coef * v;
        }
        m.offsets.push_back(off);
      }
    }
  } else {
    // Face k: region k (t-dependent ones evaluated per point); the last face is the constant 1 that carries the
    // folded t-independent terms coef * value.
    for (std::size_t k = 0; k < regions.size(); ++k) {
      engine::Face f;
      f.name = regions[k].label;
      f.type = regions[k].type;
      f.value = uses_t[k] ? Expression(regions[k].value.text(), engine::node_variables())
                          : Expression("0", engine::node_variables());
      m.faces.push_back(std::move(f));
    }
    engine::Face one;
    one.name = "constant";
    one.value = Expression("1", engine::node_variables());
    m.faces.push_back(std::move(one));
    const int const_face = int(regions.size());
    m.data_ptr.reserve(ng + 1);
    m.data.reserve(n_data);
    m.data_ptr.push_back(0);
    for (const auto& ch : chunks) {
      std::size_t q = 0;
      for (std::int64_t c : ch.ndata) {
        for (std::int64_t i = 0; i < c; ++i, ++q) {
          const DataT& t = ch.data[q];
          if (uses_t[std::size_t(t.region)]) m.data.push_back({t.region, t.point, t.coef});
          else m.data.push_back({const_face, t.point, t.coef * value_at(values[std::size_t(t.region)], t, 0.0)});
        }
        m.data_ptr.push_back(std::int64_t(m.data.size()));
      }
    }
  }
  if (region_of) {
    region_of->clear();
    region_of->reserve(ng);
    for (const auto& ch : chunks) region_of->insert(region_of->end(), ch.region.begin(), ch.region.end());
  }
  st.terms = m.idx.size();
  st.data_terms = m.data.size();
  st.bytes = engine::Constraints::bytes_of(g, m);
  if (stats_out) *stats_out = st;
  return m;
}

engine::Constraints make_constraints(const Grid& g, const Domain& d, const Shape& omega,
                                        const std::vector<BoundaryRegion>& regions, double delta, double nu,
                                        const MirrorOptions& opt, int threads, MapStats* stats) {
  return engine::Constraints(g, d, build_constraint_maps(g, d, omega, regions, delta, nu, opt, threads, stats),
                                delta, nu, threads);
}

}  // namespace horizon::geometry
