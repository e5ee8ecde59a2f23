// Fictitious-node maps on curved boundaries (App. A generalised): mirror through the closest boundary point, per-region data.
#pragma once
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "horizon/core/expression.hpp"
#include "horizon/engine/constraints.hpp"
#include "horizon/engine/domain.hpp"
#include "horizon/core/grid.hpp"
#include "horizon/geometry/shape.hpp"

namespace horizon::geometry {

/// Variables of boundary values: node_variables() (x, y, z, u, t, delta, nu; u = 0) and nx, ny, nz, Omega's
/// outward unit normal at the boundary point. A value may use the normal only when it does not depend on t.
const std::vector<std::string>& boundary_variables();
/// Variables of `where` selectors: x, y, z.
const std::vector<std::string>& where_variables();

/// A local condition on part of the boundary. A boundary point x_b (with its piece) belongs to the first region
/// whose `on` (if not empty) names its piece (piece_matches) and whose `where` (if given) is nonzero at x_b.
struct BoundaryRegion {
  std::string label;                  ///< for messages, e.g. "boundary.regions[1]"
  std::string on;                     ///< primitive or face name; empty: any piece
  std::optional<Expression> where;    ///< over where_variables()
  engine::BcType type = engine::BcType::dirichlet;
  Expression value{"0", boundary_variables()};  ///< u_b (Dirichlet) or q_b = grad u . n (Neumann), over boundary_variables()
};

struct MirrorOptions {
  engine::Mirror mirror = engine::Mirror::interpolate;
  bool average_ties = true;   ///< false: the first tied piece wins (today's box-cutout rule, for comparisons)
  int max_reflections = 8;    ///< sequential reflections allowed for one Gamma node (convex corners: one per face)
  /// Neumann pieces, third-order mirror values: u(x_m) by tensor-product quadratic (3-point Lagrange) interpolation
  /// around the nearest node (9 / 27 terms) when those nodes are all in Omega; near the boundary, a quadratic
  /// along the inward normal with slope -q at x_b through two quadratically interpolated points deeper in
  /// (see build_constraint_maps); else the bilinear rules. Why: the bilinear mirror's O(h^2) error enters a
  /// Neumann condition as an O(h^2/delta) flux error, first order in delta at fixed m (measured, docs/geometry.md).
  /// Costs more terms per Neumann Gamma node (9 / 27, two stencils near the boundary), which engine::StencilMaps
  /// holds compact: 31-35 B per Gamma node as for the bilinear mirror (flat: ~130 / ~180 B instead of ~85 / ~135).
  bool neumann_quadratic = true;
  /// Interpolation fractions rounded to multiples of 2^-32 (engine::quantize_fraction), so that the stencils
  /// compact (engine::StencilMaps: ~30 B per Gamma node instead of ~80 / ~140 in 2D / 3D). It moves a mirror
  /// point by at most 2^-33 h_a per axis: a linear field is then reproduced on Gamma to
  /// 2^-33 A sum_a h_a |du/dx_a| (A the sum of |weights| of the mirror values, 1 for a plain mirror) instead of to
  /// round-off. false: exact fractions, flat maps.
  bool quantize = true;
};

/// What the builder did (for docs, tests and summaries).
struct MapStats {
  std::size_t gamma = 0;              ///< Gamma nodes
  std::size_t terms = 0;              ///< Omega terms (idx/w entries)
  std::size_t data_terms = 0;         ///< boundary-data terms kept (0 when nothing depends on t)
  std::size_t reflections = 0;        ///< reflections made (all levels)
  std::size_t tied_nodes = 0;         ///< Gamma nodes whose first reflection averaged tied pieces
  std::size_t sequential = 0;         ///< reflections of an image still outside Omega (convex corners)
  std::size_t quadratic = 0;          ///< Neumann mirrors interpolated quadratically
  std::size_t fallback_boundary = 0;  ///< mirror stencils that left Omega: the boundary value entered
  std::size_t fallback_fit = 0;       ///< ... and no stencil in Omega along the normal: least-squares linear fit
  std::size_t fallback_nearest = 0;   ///< ... and the fit was singular: nearest Omega node
  std::size_t bytes = 0;              ///< engine::Constraints::bytes_of: what the Constraints built from them hold
  std::vector<std::size_t> region_nodes;  ///< Gamma nodes each region covers
  double bytes_per_gamma() const { return gamma ? double(bytes) / double(gamma) : 0.0; }
};

/// The maps u_Gamma = c(t) + sum_j w_j u_j for every Gamma node of d, by App. A generalised to curved boundaries.
/// For a point x outside Omega, omega.reflect gives the piece(s) to reflect through: closest boundary point x_b,
/// Omega's outward unit normal n, d = |x - x_b| (x = x_b + d n), mirror point x_m = x_b - d n, and
///   Dirichlet  u(x) = 2 g(x_b, t) - u(x_m),        Neumann  u(x) = u(x_m) + 2 q(x_b, t) d.
/// u(x_m): bilinear (2D) / trilinear (3D) interpolation over the grid cell holding x_m when all its corners with
/// a nonzero weight are Omega nodes. Otherwise (x_m near the boundary): if x_m is outside Omega (a convex corner of
/// an intersection), it is reflected again (sequential reflections, at most max_reflections); if inside, the
/// boundary value enters as in today's 1D face rule: along the normal, x_f = x_b - L n with the smallest L > d at
/// which the ray crosses a grid line/plane whose (dim-1)-linear stencil lies in Omega, and
///   Dirichlet  u(x_m) = (d/L) u(x_f) + (1 - d/L) g(x_b),   Neumann  u(x_m) = u(x_f) + (L - d) q(x_b)
/// (linear along the normal: second order); when no such L <= d + 3 sqrt(dim) h_max exists (near convex corners),
/// a least-squares linear fit over the Omega nodes of the 4^dim nodes around x_m (6^dim if singular; exact for
/// linear fields), and only when that is singular too, the nearest Omega node. Mirror::nearest: u(x_m) = u at the nearest Omega node (first order). Reflections through planar
/// axis-aligned faces from a grid node use today's Constraints 1D rule (interpolation along the normal between
/// node lines, the face value entering near the face), so that axis-aligned boxes give the same maps bit for bit.
/// Tied pieces (Tolerances::tie) are averaged: each reflection with weight 1/k. Data terms are dropped when no
/// used region depends on t (offsets evaluated once); t-independent regions are folded into a constant face.
/// Throws InputError: a region that covers no Gamma node, Gamma nodes that no region covers (count, bounding box of
/// their boundary points, an example), a value using nx/ny/nz and t, a Gamma node still outside Omega after
/// max_reflections reflections, or one whose mirror finds no Omega node, or a t-independent value that is not
/// finite at a boundary point. region_of (optional): per Gamma node (d.gamma order), 1 + the region of its first
/// boundary point.
engine::ConstraintMaps build_constraint_maps(const Grid& g, const engine::Domain& d,
                                                const Shape& omega, const std::vector<BoundaryRegion>& regions,
                                                double delta, double nu, const MirrorOptions& opt, int threads,
                                                MapStats* stats = nullptr,
                                                std::vector<std::uint16_t>* region_of = nullptr);

/// Constraints from build_constraint_maps (the additive engine::Constraints constructor).
engine::Constraints make_constraints(const Grid& g, const engine::Domain& d, const Shape& omega,
                                        const std::vector<BoundaryRegion>& regions, double delta, double nu,
                                        const MirrorOptions& opt, int threads, MapStats* stats = nullptr);

}  // namespace horizon::geometry
