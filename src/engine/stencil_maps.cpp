// Compact fictitious-node maps: tensor stencils found in the flat maps, verified bit for bit, stored as offset + fractions.
#include "horizon/engine/stencil_maps.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace horizon::engine {
namespace {

constexpr double kScale = 4294967296.0;  // 2^32
constexpr double kInv = 1.0 / kScale;
constexpr std::int64_t kMaxRel = std::int64_t(1) << 29;  // |base - gamma| < 2^29: the code's 30 bits
constexpr std::int64_t kAhead = 8;                        // apply: prefetch distance, in stencil nodes

enum Kind : char { point, unit, scaled, pair, constant, generic };
constexpr std::uint32_t kZero[3] = {0, 0, 0};  // the fractions of a point

// One axis of a tensor stencil: its 1D weights and index offsets (a single 1 at offset 0 when inactive).
struct Axis {
  int n = 1;
  double W[3] = {1, 0, 0};
  std::int64_t off[3] = {0, 0, 0};
};

// The builders' 1D factors, written as they write them (fictitious.cpp: stencil, quadratic_stencil).
Axis linear_axis(std::uint32_t fb, std::int64_t s) {
  Axis x;
  if (fb == 0) return x;
  const double f = double(fb) * kInv;
  x.n = 2;
  x.W[0] = 1 - f;
  x.W[1] = f;
  x.off[1] = s;
  return x;
}

Axis quadratic_axis(std::uint32_t fb, std::int64_t s) {
  Axis x;
  const std::int32_t tb = std::bit_cast<std::int32_t>(fb);
  if (tb == 0) return x;
  const double t = double(tb) * kInv;
  x.n = 3;
  lagrange3(t, x.W);
  x.off[0] = -s;
  x.off[2] = s;
  return x;
}

struct Record {
  std::int32_t code = 0;
  std::uint32_t frac[3] = {0, 0, 0};
  double sigma = 1;
};

}  // namespace

double quantize_fraction(double f) { return std::nearbyint(f * kScale) * kInv; }

struct StencilMaps::Stencil {
  std::int64_t base = 0;
  double sigma = 1;  // +-1 for unit stencils: sigma * w is then exactly the builders' +-w
  Axis ax[3];
};

namespace {

// The sigma of a unit stencil or point: the sign bit of its code.
double unit_sigma(std::int32_t code) { return (code & 1) ? -1.0 : 1.0; }

// The stencil of a record for node gam (strides of the padded grid, dim axes).
template <class S>
S make_stencil(int dim, const std::int64_t* stride, std::int64_t gam, std::int32_t code, const std::uint32_t* frac,
               double sigma) {
  S s;
  const bool quad = (code & 2) != 0;
  s.base = gam + (code >> 2);
  s.sigma = sigma;
  for (int a = 0; a < dim; ++a) s.ax[a] = quad ? quadratic_axis(frac[a], stride[a]) : linear_axis(frac[a], stride[a]);
  return s;
}

// Terms of a stencil in the builders' order (axis 0 fastest), weights as the builders compute them:
// the product of the 1D factors in axis order, times sigma.
template <class S, class F>
void stencil_terms(int dim, const S& s, F&& f) {
  for (int i2 = 0; i2 < s.ax[2].n; ++i2)
    for (int i1 = 0; i1 < s.ax[1].n; ++i1)
      for (int i0 = 0; i0 < s.ax[0].n; ++i0) {
        double w = 1;
        w *= s.ax[0].W[i0];
        if (dim > 1) w *= s.ax[1].W[i1];
        if (dim > 2) w *= s.ax[2].W[i2];
        f(s.base + s.ax[0].off[i0] + s.ax[1].off[i1] + s.ax[2].off[i2], s.sigma * w);
      }
}

// Tries to write node gam's n terms as a tensor stencil; true when the rebuilt stencil matches bit for bit.
template <class S>
bool encode(int dim, const std::int64_t* stride, std::int64_t gam, const std::int64_t* idx, const double* w,
            std::int64_t n, Record& rec, bool& is_scaled) {
  if (n < 1 || n > 27) return false;
  double sum = 0, sum_abs = 0;
  for (std::int64_t q = 0; q < n; ++q) {
    sum += w[q];
    sum_abs += std::abs(w[q]);
  }
  for (int quad = 0; quad < 2; ++quad)
    for (int mask = quad; mask < (1 << dim); ++mask) {
      const int radix = quad ? 3 : 2;
      int act[3], m = 0;
      std::int64_t count = 1;
      for (int a = 0; a < dim; ++a)
        if ((mask >> a) & 1) {
          act[m++] = a;
          count *= radix;
        }
      if (count != n) continue;
      std::uint32_t fb[3] = {0, 0, 0};
      bool ok = true;
      std::int64_t place = 1;
      for (int p = 0; p < m && ok; ++p, place *= radix) {
        const int a = act[p];
        double lo = 0, hi = 0;
        for (std::int64_t q = 0; q < n; ++q) {
          const std::int64_t digit = (q / place) % radix;
          if (quad) {
            if (digit == 0) lo += w[q];
            if (digit == 2) hi += w[q];
          } else if (digit == 1) {
            hi += std::abs(w[q]);
          }
        }
        const double f = quad ? (sum != 0 ? (hi - lo) / sum : 0.0) : (sum_abs != 0 ? hi / sum_abs : 0.0);
        if (!std::isfinite(f)) ok = false;
        if (!ok) break;
        const double r = std::nearbyint(f * kScale);
        if (quad) {
          if (r == 0 || r < -2147483648.0 || r > 2147483647.0) ok = false;
          else fb[a] = std::bit_cast<std::uint32_t>(std::int32_t(r));
        } else {
          if (r < 1 || r > 4294967295.0) ok = false;
          else fb[a] = std::uint32_t(r);
        }
      }
      if (!ok) continue;
      std::int64_t origin = idx[0];
      if (quad)
        for (int p = 0; p < m; ++p) origin += stride[act[p]];
      const std::int64_t rel = origin - gam;
      if (rel <= -kMaxRel || rel >= kMaxRel) return false;
      std::int32_t code = std::int32_t(rel * 4 + (quad ? 2 : 0));
      // Sigma from the first term, then its neighbours in case the division rounded.
      S probe = make_stencil<S>(dim, stride, gam, code, fb, 1.0);
      double w0 = 0;
      bool idx_ok = true;
      std::int64_t q = 0;
      stencil_terms(dim, probe, [&](std::int64_t i, double t) {
        if (q == 0) w0 = t;
        idx_ok = idx_ok && i == idx[q];
        ++q;
      });
      if (!idx_ok) continue;
      const double c0 = w[0] / w0;
      const double inf = std::numeric_limits<double>::infinity();
      for (double sigma : {c0, std::nextafter(c0, inf), std::nextafter(c0, -inf)}) {
        const bool is_unit = sigma == 1.0 || sigma == -1.0;
        S s = make_stencil<S>(dim, stride, gam, code, fb, sigma);
        bool same = true;
        q = 0;
        stencil_terms(dim, s, [&](std::int64_t, double t) {
          same = same && t == w[q];
          ++q;
        });
        if (!same) continue;
        rec.code = code | (sigma == -1.0 ? 1 : 0);
        for (int a = 0; a < 3; ++a) rec.frac[a] = fb[a];
        rec.sigma = sigma;
        is_scaled = !is_unit;
        return true;
      }
    }
  return false;
}

struct FlatRef {
  const std::vector<std::int64_t>& ptr;
  const std::vector<std::int64_t>& idx;
  const std::vector<double>& w;
};

// Kind and records of every node (a pair's second stencil in recs2).
template <class S>
void classify_nodes(const Grid& g, const std::vector<std::int64_t>& gamma, const FlatRef& flat,
                    std::vector<char>& kind, std::vector<Record>* recs, std::vector<Record>* recs2) {
  const std::size_t ng = gamma.size();
  if (flat.ptr.size() != ng + 1 || flat.ptr.front() != 0 || std::size_t(flat.ptr.back()) != flat.idx.size() ||
      flat.idx.size() != flat.w.size())
    throw std::invalid_argument("StencilMaps: inconsistent term arrays (ptr, idx, w)");
  if (ng > std::numeric_limits<std::uint32_t>::max()) throw std::invalid_argument("StencilMaps: more than 2^32 nodes");
  const std::int64_t stride[3] = {1, g.padded_x(), g.padded_x() * g.cells[1]};
  kind.assign(ng, generic);
  if (recs) recs->assign(ng, Record{});
  if (recs2) recs2->assign(ng, Record{});
  for (std::size_t k = 0; k < ng; ++k) {
    const std::int64_t p0 = flat.ptr[k], n = flat.ptr[k + 1] - p0;
    if (n < 0) throw std::invalid_argument("StencilMaps: decreasing ptr");
    if (n == 0) {
      kind[k] = constant;
      continue;
    }
    Record r;
    bool sc = false;
    const std::int64_t* idx = flat.idx.data() + p0;
    const double* w = flat.w.data() + p0;
    if (encode<S>(g.dim, stride, gamma[k], idx, w, n, r, sc)) {
      kind[k] = sc ? scaled : (r.frac[0] | r.frac[1] | r.frac[2]) == 0 && (r.code & 2) == 0 ? point : unit;
      if (recs) (*recs)[k] = r;
      continue;
    }
    // Two stencils one after the other (the third-order Neumann rule near the boundary).
    for (std::int64_t n1 : {1, 2, 3, 4, 8, 9, 27}) {
      const std::int64_t n2 = n - n1;
      if (n2 < 1 || n2 > 27) continue;
      Record r2;
      bool sc2 = false;
      if (encode<S>(g.dim, stride, gamma[k], idx, w, n1, r, sc) &&
          encode<S>(g.dim, stride, gamma[k], idx + n1, w + n1, n2, r2, sc2)) {
        kind[k] = pair;
        if (recs) (*recs)[k] = r;
        if (recs2) (*recs2)[k] = r2;
        break;
      }
    }
  }
}

}  // namespace

StencilMaps::StencilMaps(const Grid& g, std::vector<std::int64_t> gamma, const std::vector<std::int64_t>& ptr,
                         const std::vector<std::int64_t>& idx, const std::vector<double>& w)
    : dim_(g.dim), stride_{1, g.padded_x(), g.padded_x() * g.cells[1]} {
  const FlatRef flat{ptr, idx, w};
  std::vector<char> kind;
  std::vector<Record> recs, recs2;
  classify_nodes<Stencil>(g, gamma, flat, kind, &recs, &recs2);
  const std::size_t ng = gamma.size();
  for (char k : kind) {
    counts_.point += k == point;
    counts_.unit += k == unit;
    counts_.scaled += k == scaled;
    counts_.pair += k == pair;
    counts_.constant += k == constant;
    counts_.generic += k == generic;
  }
  order_.reserve(ng);
  for (char want : {point, unit, scaled, pair, constant, generic})
    for (std::size_t k = 0; k < ng; ++k)
      if (kind[k] == want) order_.push_back(std::uint32_t(k));
  const std::size_t nst = counts_.point + counts_.unit + counts_.scaled;
  gamma_.reserve(ng);
  code_.reserve(nst);
  frac_.reserve((nst - counts_.point) * std::size_t(dim_));
  sigma_.reserve(counts_.scaled);
  std::size_t gen_terms = 0;
  pcode_.reserve(2 * counts_.pair);
  pfrac_.reserve(2 * counts_.pair * std::size_t(dim_));
  psigma_.reserve(2 * counts_.pair);
  for (std::size_t j = nst + counts_.pair + counts_.constant; j < ng; ++j)
    gen_terms += std::size_t(flat.ptr[order_[j] + 1] - flat.ptr[order_[j]]);
  gptr_.reserve(counts_.generic + 1);
  gidx_.reserve(gen_terms);
  gw_.reserve(gen_terms);
  for (std::size_t j = 0; j < ng; ++j) {
    const std::size_t k = order_[j];
    gamma_.push_back(gamma[k]);
    if (kind[k] == point) {
      code_.push_back(recs[k].code);
    } else if (kind[k] == unit || kind[k] == scaled) {
      code_.push_back(recs[k].code);
      for (int a = 0; a < dim_; ++a) frac_.push_back(recs[k].frac[a]);
      if (kind[k] == scaled) sigma_.push_back(recs[k].sigma);
    } else if (kind[k] == pair) {
      for (const Record* r : {&recs[k], &recs2[k]}) {
        pcode_.push_back(r->code);
        for (int a = 0; a < dim_; ++a) pfrac_.push_back(r->frac[a]);
        psigma_.push_back(r->sigma);
      }
    } else if (kind[k] == generic) {
      for (std::int64_t q = flat.ptr[k]; q < flat.ptr[k + 1]; ++q) {
        gidx_.push_back(flat.idx[std::size_t(q)]);
        gw_.push_back(flat.w[std::size_t(q)]);
      }
      gptr_.push_back(std::int64_t(gidx_.size()));
    }
  }
}

std::size_t StencilMaps::encoded_bytes(const Grid& g, const std::vector<std::int64_t>& gamma,
                                       const std::vector<std::int64_t>& ptr, const std::vector<std::int64_t>& idx,
                                       const std::vector<double>& w) {
  const FlatRef flat{ptr, idx, w};
  std::vector<char> kind;
  classify_nodes<Stencil>(g, gamma, flat, kind, nullptr, nullptr);
  std::size_t pt = 0, st = 0, sc = 0, pr = 0, gen = 0, gen_terms = 0;
  for (std::size_t k = 0; k < kind.size(); ++k) {
    pt += kind[k] == point;
    st += kind[k] == unit || kind[k] == scaled;
    sc += kind[k] == scaled;
    pr += kind[k] == pair;
    if (kind[k] == generic) {
      ++gen;
      gen_terms += std::size_t(flat.ptr[k + 1] - flat.ptr[k]);
    }
  }
  return 8 * gamma.size() + 4 * pt + st * 4 * std::size_t(1 + g.dim) + 8 * sc + pr * (8 * std::size_t(1 + g.dim) + 16) +
         8 * (gen + 1) + 16 * gen_terms;
}

StencilMaps::Stencil StencilMaps::stencil(std::size_t r) const {
  const std::size_t np = counts_.point, nu = np + counts_.unit;
  return make_stencil<Stencil>(dim_, stride_, gamma_[r], code_[r],
                               r < np ? kZero : frac_.data() + (r - np) * std::size_t(dim_),
                               r >= nu ? sigma_[r - nu] : unit_sigma(code_[r]));
}

template <class F>
void StencilMaps::for_each_term(std::size_t k, F&& f) const {
  const std::size_t nst = counts_.point + counts_.unit + counts_.scaled, np = nst + counts_.pair;
  const std::size_t g0 = np + counts_.constant;
  if (k < nst) {
    stencil_terms(dim_, stencil(k), f);
  } else if (k < np) {
    for (std::size_t i = 2 * (k - nst); i < 2 * (k - nst) + 2; ++i)
      stencil_terms(dim_, make_stencil<Stencil>(dim_, stride_, gamma_[k], pcode_[i], pfrac_.data() + i * std::size_t(dim_),
                                                psigma_[i]), f);
  } else if (k >= g0) {
    const std::size_t j = k - g0;
    for (std::int64_t q = gptr_[j]; q < gptr_[j + 1]; ++q) f(gidx_[std::size_t(q)], gw_[std::size_t(q)]);
  }
}

namespace {

// v + the stencil's terms against u, D = dim. Multilinear stencils with every axis active, or none, take unrolled
// paths; every path forms the weights as stencil_terms does ((W0 W1) W2, then times sigma, -1 or +1: the same
// bits) and adds the terms in its order, so the sum is bit for bit the flat maps'.
template <int D, class S, class T>
[[gnu::always_inline]] inline double stencil_sum(const std::int64_t* stride, std::int64_t gam, std::int32_t code,
                                                 const std::uint32_t* frac, double sigma, const T* u, double v) {
  const std::int64_t b = gam + (code >> 2);
  if ((code & 2) == 0) {
    int active = 0;
    for (int a = 0; a < D; ++a) active += frac[a] != 0;
    if (active == 0) return v + sigma * double(u[b]);  // sigma * 1: the builder's weight
    if (active == D) {
      double W[3][2];
      for (int a = 0; a < D; ++a) {
        const double f = double(frac[a]) * kInv;
        W[a][0] = 1 - f;
        W[a][1] = f;
      }
      if constexpr (D == 3) {
        for (int i2 = 0; i2 < 2; ++i2)
          for (int i1 = 0; i1 < 2; ++i1) {
            const std::int64_t o = b + i1 * stride[1] + i2 * stride[2];
            v += sigma * ((W[0][0] * W[1][i1]) * W[2][i2]) * double(u[o]);
            v += sigma * ((W[0][1] * W[1][i1]) * W[2][i2]) * double(u[o + 1]);
          }
      } else if constexpr (D == 2) {
        for (int i1 = 0; i1 < 2; ++i1) {
          v += sigma * (W[0][0] * W[1][i1]) * double(u[b + i1 * stride[1]]);
          v += sigma * (W[0][1] * W[1][i1]) * double(u[b + i1 * stride[1] + 1]);
        }
      } else {
        v += sigma * W[0][0] * double(u[b]);
        v += sigma * W[0][1] * double(u[b + 1]);
      }
      return v;
    }
  }
  const S st = make_stencil<S>(D, stride, gam, code, frac, sigma);
  stencil_terms(D, st, [&](std::int64_t i, double w) { v += w * double(u[i]); });
  return v;
}

}  // namespace

template <int D, class T>
void StencilMaps::apply_dim(const double* c, T* u, T* also, int threads) const {
  const std::int64_t n0 = std::int64_t(counts_.point), nu = n0 + std::int64_t(counts_.unit);
  const std::int64_t nst = nu + std::int64_t(counts_.scaled);
  const std::int64_t np = nst + std::int64_t(counts_.pair), g0 = np + std::int64_t(counts_.constant);
  const std::int64_t ng = std::int64_t(gamma_.size());
  auto store = [&](std::int64_t k, double v) {
    const std::int64_t n = gamma_[std::size_t(k)];
    u[n] = T(v);
    if (also) also[n] = T(v);
  };
#pragma omp parallel num_threads(threads)
  {
#pragma omp for schedule(static) nowait
    for (std::int64_t k = 0; k < n0; ++k) {  // one node, weight +-1
      const std::int32_t code = code_[std::size_t(k)];
      const double v = c ? c[k] : 0.0;
      store(k, v + unit_sigma(code) * double(u[gamma_[std::size_t(k)] + (code >> 2)]));
    }
#pragma omp for schedule(static) nowait
    for (std::int64_t k = n0; k < nst; ++k) {
      const std::size_t r = std::size_t(k - n0);  // its fractions' record
      if (k + kAhead < nst) {  // the rows a stencil kAhead nodes on reads: their cache lines are then on the way
        const std::size_t j = std::size_t(k + kAhead);
        const T* p = u + gamma_[j] + (code_[j] >> 2);
        const std::uint32_t* f = frac_.data() + (r + std::size_t(kAhead)) * D;
        __builtin_prefetch(p);
        if constexpr (D > 1)
          if (f[1]) __builtin_prefetch(p + stride_[1]);
        if constexpr (D > 2)
          if (f[2]) {
            __builtin_prefetch(p + stride_[2]);
            if (f[1]) __builtin_prefetch(p + stride_[1] + stride_[2]);
          }
      }
      const std::int32_t code = code_[std::size_t(k)];
      const double sigma = k >= nu ? sigma_[std::size_t(k - nu)] : unit_sigma(code);
      store(k, stencil_sum<D, Stencil>(stride_, gamma_[std::size_t(k)], code, frac_.data() + r * D, sigma, u,
                                       c ? c[k] : 0.0));
    }
#pragma omp for schedule(static) nowait
    for (std::int64_t k = nst; k < np; ++k) {
      double v = c ? c[k] : 0.0;
      for (std::size_t i = 2 * std::size_t(k - nst); i < 2 * std::size_t(k - nst) + 2; ++i)
        v = stencil_sum<D, Stencil>(stride_, gamma_[std::size_t(k)], pcode_[i], pfrac_.data() + i * D, psigma_[i], u, v);
      store(k, v);
    }
#pragma omp for schedule(static) nowait
    for (std::int64_t k = np; k < g0; ++k) store(k, c ? c[k] : 0.0);
#pragma omp for schedule(static)
    for (std::int64_t k = g0; k < ng; ++k) {
      double v = c ? c[k] : 0.0;
      const std::size_t j = std::size_t(k - g0);
      for (std::int64_t q = gptr_[j]; q < gptr_[j + 1]; ++q) v += gw_[std::size_t(q)] * double(u[gidx_[std::size_t(q)]]);
      store(k, v);
    }
  }
}

template <class T>
void StencilMaps::apply(const double* c, T* u, T* also, int threads) const {
  if (dim_ == 1) apply_dim<1>(c, u, also, threads);
  else if (dim_ == 2) apply_dim<2>(c, u, also, threads);
  else apply_dim<3>(c, u, also, threads);
}

template void StencilMaps::apply<double>(const double*, double*, double*, int) const;
template void StencilMaps::apply<float>(const double*, float*, float*, int) const;

StencilMaps::Flat StencilMaps::flat() const {
  Flat f;
  f.ptr.reserve(gamma_.size() + 1);
  for (std::size_t k = 0; k < gamma_.size(); ++k) {
    for_each_term(k, [&](std::int64_t i, double w) {
      f.idx.push_back(i);
      f.w.push_back(w);
    });
    f.ptr.push_back(std::int64_t(f.idx.size()));
  }
  return f;
}

std::vector<std::int64_t> StencilMaps::read_nodes() const {
  std::vector<std::int64_t> r;
  for (std::size_t k = 0; k < gamma_.size(); ++k) for_each_term(k, [&](std::int64_t i, double) { r.push_back(i); });
  std::sort(r.begin(), r.end());
  r.erase(std::unique(r.begin(), r.end()), r.end());
  return r;
}

std::size_t StencilMaps::max_terms() const {
  std::size_t m = 0;
  for (std::size_t k = 0; k < gamma_.size(); ++k) {
    std::size_t n = 0;
    for_each_term(k, [&](std::int64_t, double) { ++n; });
    m = std::max(m, n);
  }
  return m;
}

std::size_t StencilMaps::bytes() const {
  return 8 * gamma_.size() + 4 * code_.size() + 4 * frac_.size() + 8 * sigma_.size() + 4 * pcode_.size() +
         4 * pfrac_.size() + 8 * psigma_.size() + 8 * gptr_.size() + 8 * gidx_.size() + 8 * gw_.size();
}

}  // namespace horizon::engine
