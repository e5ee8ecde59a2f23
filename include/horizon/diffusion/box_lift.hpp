// The exact-in-time solution of the EC problem on the Omega box without its cutouts, for data that vary along one
// axis only (`time.lift: box`): a 1D cosine / sine expansion plus the node layers of whole-sample Dirichlet faces.
#pragma once
#include "horizon/diffusion/common.hpp"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "horizon/diffusion/spec.hpp"

namespace horizon::diffusion {

/// W(t): the semi-discrete solution of W' = nu L E(W, t) on the nodes of the Omega box B (Omega without its cutouts),
/// E the run's nearest-node fictitious-node maps (App. A), W(0) = u0 on B. Conditions (unsupported() says which one
/// fails): Neumann faces with zero flux, constant Dirichlet data on the two faces of at most one axis a, u0 a
/// function of x_a alone (a: the Dirichlet axis, else the one axis u0 depends on), and every face where the nearest
/// mirror reflects about the outermost node layer (whole-sample: the face within h/4 of that layer) or about the
/// midpoint beyond it (half-sample). W then depends on x_a alone: with mu_bar(p) = sum of mu dV over the stencil's
/// plane at offset p along a, the lift l (affine, u_b on the Dirichlet layers or midpoints) and e = W - l,
///   e = sum_k o_k(t) phi_k(r),  o_k' = lambda_k o_k + A_k exp(c t),  lambda_k = nu (mu_bar(0) + 2 sum_p mu_bar(p)
///   cos(theta_k p) - beta^N),
/// phi_k the cosine (Neumann) or sine (Dirichlet) modes of the even / odd reflection about the layer or midpoint
/// (DCT-I, DST-I, DCT-II, DST-II frequencies). A whole-sample Dirichlet face's own layer is not odd: it sees only
/// itself, e_L(t) = e_L(0) exp(c t) with c = nu (mu_bar(0) - beta^N), and feeds the planes within the horizon
/// (A_k: its projection). This is exact to round-off: F(W(t), t) = W'(t) on every node of Omega away from the cutouts
/// (tests/unit/test_box_lift.cpp). Units: W as u, W' as u / time; n = nodes of B along a (tables are O(n^2) to evaluate).
class BoxLift {
 public:
  /// "" when the lift can be built for s, else what stands in the way (the deck error at time.lift).
  static std::string unsupported(const DiffusionSpec& s);
  /// omega: the padded indices of the Omega nodes on s.grid (Domain::omega, serial).
  BoxLift(const DiffusionSpec& s, const std::vector<std::int64_t>& omega);
  /// The axis W varies along, and the nodes of B on it.
  int axis() const { return axis_; }
  std::int64_t nodes() const { return n_; }
  /// Per Omega node (Domain::omega order): its layer r = 0..nodes()-1 along axis().
  const std::vector<std::uint32_t>& layer_of_omega() const { return layer_; }
  /// w[r] <- W(t), wdot[r] <- W'(t) on the layers r = 0..nodes()-1 (either may be null), t >= 0.
  void tables(double t, double* w, double* wdot) const;
  /// The layer along axis() of the node at padded index `padded` of s.grid when the node lies in B (within the
  /// outermost node layers of every axis: an Omega node, or a Gamma or gap node of a cutout), else -1 (beyond a face
  /// of the box: a Gamma node of the box's own, whose value E gives W as for the box alone).
  std::int64_t box_layer(std::int64_t padded) const;
  /// The node's layer along axis() when it lies within B's layers on that axis (beyond B's faces on the other axes or
  /// not: there W_B, constant across those zero-flux faces, is W of this layer), else -1.
  std::int64_t axis_layer(std::int64_t padded) const;

 private:
  int axis_ = 0;
  bool layers_ = false;  // whole-sample Dirichlet: the two outermost layers evolve on their own
  std::int64_t n_ = 0, m_ = 0, first_ = 0;  // nodes of B along the axis, modes, the first mode's node (1 with layers)
  double c_ = 0, eb0_ = 0, et0_ = 0;
  std::vector<double> phi_, lambda_, o0_, a_, ell_;  // phi_: m_ x n_ (mode k at node r: phi_[k n_ + r])
  std::vector<std::uint32_t> layer_;
  std::int64_t px_ = 1, ny_ = 1;                             // padded x extent, nodes along y (padded index decoding)
  std::array<std::array<std::int64_t, 2>, 3> box_{};         // first and last node of B per axis
};

}  // namespace horizon::diffusion
