// Compact storage of the fictitious-node maps: tensor-product stencils as a base offset and fixed-point fractions.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include "horizon/core/grid.hpp"

namespace horizon::engine {

/// f rounded to the nearest multiple of 2^-32 (the resolution of the fractions StencilMaps stores: 2.3e-10 of a
/// cell, the order of the 1e-10 snap to node lines the map builders already make). Map builders round the
/// fractions of their interpolation stencils with it, so that those stencils compact.
double quantize_fraction(double f);

/// The 3-point Lagrange factors at offset t from the middle node (nodes at -1, 0, 1): t(t-1)/2, 1 - t^2, t(t+1)/2,
/// formed as the third-order stencils of the map builders and StencilMaps both form them (bit for bit).
inline void lagrange3(double t, double w[3]) {
  w[0] = 0.5 * t * (t - 1);
  w[1] = 1 - t * t;
  w[2] = 0.5 * t * (t + 1);
}

/// The linear maps u[gamma_k] = sum_{q in node k} w_q u[idx_q] of the constraints, regrouped by kind (the offsets
/// c_k live in Constraints). A node whose terms are exactly a tensor-product stencil, in the builder's term order,
///   multilinear   w = sigma * prod_a (1 - f_a | f_a)                       over the 2^|A| corners base + {0,1}^A
///   quadratic     w = sigma * prod_a (t(t-1)/2 | 1 - t^2 | t(t+1)/2)       over the 3^|A| nodes centre + {-1,0,1}^A
/// (A the axes with a nonzero fraction, f_a and t_a multiples of 2^-32, products taken in axis order) is kept as
/// one 32-bit base offset (with the kind and the sign of sigma = +-1) and dim 32-bit fractions, plus a double
/// sigma when it is not +-1 (a single term of weight +-1, a point, keeps only the offset); a node whose terms are two such stencils one after the other (the third-order
/// Neumann rule near the boundary) keeps both, each with a double sigma; a node without terms costs nothing; any
/// other node keeps its terms (8 B index + 8 B weight each). Encoding is verified: a node is compacted only when the stencil rebuilt from the stored
/// numbers gives its indices and weights bit for bit, so apply() gives the same values as the flat maps.
class StencilMaps {
 public:
  /// Flat form: node k reads the terms q in [ptr[k], ptr[k+1]) (idx: padded indices, w: weights).
  struct Flat {
    std::vector<std::int64_t> ptr{0}, idx;
    std::vector<double> w;
  };
  struct Counts {
    std::size_t point = 0, unit = 0, scaled = 0, pair = 0, constant = 0, generic = 0;
  };

  StencilMaps() = default;
  /// Encodes the flat maps (ptr, idx, w as in Flat) of the nodes gamma (padded indices of g). The nodes are stored grouped by kind
  /// (points: one term of weight +-1; unit stencils, scaled stencils, pairs, no terms, generic), each group in input order; order()[j] is the input
  /// position of stored node j. Throws std::invalid_argument for inconsistent arrays.
  StencilMaps(const Grid& g, std::vector<std::int64_t> gamma, const std::vector<std::int64_t>& ptr,
              const std::vector<std::int64_t>& idx, const std::vector<double>& w);
  /// Bytes StencilMaps(g, gamma, ptr, idx, w) would hold, without building it.
  static std::size_t encoded_bytes(const Grid& g, const std::vector<std::int64_t>& gamma,
                                   const std::vector<std::int64_t>& ptr, const std::vector<std::int64_t>& idx,
                                   const std::vector<double>& w);

  /// Stored nodes (padded indices), grouped as described.
  const std::vector<std::int64_t>& gamma() const { return gamma_; }
  const std::vector<std::uint32_t>& order() const { return order_; }
  void drop_order() { std::vector<std::uint32_t>().swap(order_); }
  /// u[gamma()[k]] = c[k] + sum of node k's terms (c == nullptr: 0), and the same value into `also` when not null;
  /// computed in double, stored as T. OpenMP over the nodes with `threads` threads.
  template <class T>
  void apply(const double* c, T* u, T* also, int threads) const;
  /// The maps in flat form, in stored order (device backends upload it).
  Flat flat() const;
  /// The padded indices every map reads, sorted and unique (the halo exchange of the MPI slabs).
  std::vector<std::int64_t> read_nodes() const;
  std::size_t max_terms() const;
  /// Bytes held: gamma (8 B per node), the compact records, the generic terms; order() not counted (dropped
  /// once the owner has used it).
  std::size_t bytes() const;
  Counts counts() const { return counts_; }

 private:
  struct Stencil;
  template <class F>
  void for_each_term(std::size_t k, F&& f) const;
  template <int D, class T>
  void apply_dim(const double* c, T* u, T* also, int threads) const;
  Stencil stencil(std::size_t r) const;

  int dim_ = 1;
  std::int64_t stride_[3] = {1, 1, 1};
  std::vector<std::int64_t> gamma_;
  std::vector<std::uint32_t> order_;
  Counts counts_;
  std::vector<std::int32_t> code_;    // per point and stencil node: (base - gamma) * 4 + 2 * quadratic + (sigma == -1)
  std::vector<std::uint32_t> frac_;   // per stencil node (not points), dim entries: f * 2^32 (quadratic: t * 2^32 as int32 bits)
  std::vector<double> sigma_;         // per scaled stencil node
  std::vector<std::int32_t> pcode_;   // pairs: two codes, 2 dim fractions and two sigmas per node
  std::vector<std::uint32_t> pfrac_;
  std::vector<double> psigma_;
  std::vector<std::int64_t> gptr_{0}, gidx_;  // generic nodes
  std::vector<double> gw_;
};

}  // namespace horizon::engine
