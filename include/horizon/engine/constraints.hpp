// Values on Gamma: volume constraints g(x,t) (eq. 36) or local Dirichlet/Neumann data through fictitious nodes (App. A).
#pragma once
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "horizon/core/expression.hpp"
#include "horizon/engine/domain.hpp"
#include "horizon/core/grid.hpp"
#include "horizon/engine/node_function.hpp"
#include "horizon/engine/stencil_maps.hpp"

namespace horizon::engine {

enum class BcType { dirichlet, neumann };
enum class Mirror { interpolate, nearest };

/// A planar, axis-aligned face of Omega's boundary: the plane x_axis = position, with Omega's outward
/// normal n = sign * e_axis. `value` is u_b (Dirichlet, A.1) or q_b = grad u . n (Neumann, A.3), an
/// expression over node_variables() (u = 0).
struct Face {
  std::string name;
  int axis = 0;
  double position = 0;
  int sign = 1;
  BcType type = BcType::dirichlet;
  Expression value{"0", node_variables()};
};

/// Either a volume constraint g on all of Gamma, or faces: `outer` (faces of the Omega box; a Gamma node
/// beyond several of them, at an edge or corner, is reflected through each in turn, in axis order) and per
/// cutout the faces among which a Gamma node inside the cutout takes the nearest one.
struct BoundarySpec {
  std::optional<Expression> volume;
  std::vector<Face> outer;
  std::vector<std::vector<Face>> cutout_faces;  ///< one list per DomainSpec::cutouts entry
  /// Per cutout (empty or one per DomainSpec::cutouts entry): a volume constraint g(x,t) on the Gamma nodes inside
  /// that cutout, instead of face conditions (the way to constrain a sphere cutout next to local outer faces).
  std::vector<std::optional<Expression>> cutout_volume;
  Mirror mirror = Mirror::interpolate;
};

/// Planes along the slowest axis that the fictitious-node maps of (ds, bs) can reach beyond a node (0 with a volume
/// constraint): the halo an MPI slab needs so that every mirror value it reads is local.
std::int64_t mirror_reach_planes(const Grid& g, const DomainSpec& ds, const BoundarySpec& bs, double delta);

/// The grid's own index (g.first counted off) along f.axis of the outermost node layer on Omega's side of face f (a
/// layer within 1e-9 of the spacing of the face counts as inside).
std::int64_t first_inner_layer(const Grid& g, const Face& f);
/// Does face f (a cutout's) lie within the Omega box's extent on its axis (within 1e-9 of the spacing)? A face of a
/// cutout that crosses a symmetry plane lies beyond it and is never mirrored through.
bool within_omega_box(const Grid& g, const DomainSpec& ds, const Face& f);
/// Mirror::nearest for a node at coordinate xg beyond face f: the index of the node nearest its reflection x_b - d n,
/// or first_inner_layer(g, f) when that node lies beyond the face too.
std::int64_t nearest_mirror_layer(const Grid& g, const Face& f, double xg);

/// Fictitious-node maps built outside this class (horizon::geometry: curved boundaries, CSG, images, STL) in the
/// flat format of Constraints: Gamma node gamma[k] takes offset_k + sum over q in [ptr[k], ptr[k+1]) of
/// w[q] u[idx[q]] (idx: padded indices of Omega nodes). offset_k is `offsets[k]` when `data` is empty (nothing
/// depends on t), else sum over q in [data_ptr[k], data_ptr[k+1]) of data[q].coef * faces[data[q].face].value at
/// (data[q].point, t) (values over node_variables(), u = 0), evaluated by set_time.
struct ConstraintMaps {
  struct DataTerm {
    int face;
    std::array<double, 3> point;
    double coef;
  };
  std::vector<std::int64_t> gamma, ptr, idx;
  std::vector<double> w;
  std::vector<double> offsets;
  std::vector<std::int64_t> data_ptr;
  std::vector<DataTerm> data;
  std::vector<Face> faces;
};

/// Precomputed affine maps u_Gamma = c(t) + sum_j w_j u_j (u_j Omega nodes), O(|Gamma|) to apply.
/// Dirichlet (A.2): u(x_b + d n) = 2 u_b - u(x_b - d n). Neumann (A.4, sign corrected by a Taylor expansion):
/// u(x_b + d n) = u(x_b - d n) + 2 q_b d. The mirror value u(x_b - d n) is the nearest Omega node, or linear
/// interpolation along the normal between the two bracketing nodes; when the mirror point lies between the
/// face and the first interior node the face value enters the interpolation (u_b for Dirichlet; for Neumann
/// u(x_b) = u(x_k0) + q_b s0, s0 the distance from that node to the face), which keeps second order.
/// The linear parts are held as StencilMaps (tensor stencils compacted, bit for bit the flat maps' values); the
/// Gamma nodes are stored in StencilMaps' grouped order, which gamma_nodes() and offsets() follow.
class Constraints {
 public:
  Constraints(const Grid& g, const DomainSpec& ds, const Domain& d, BoundarySpec spec, double delta, double nu,
              int threads);
  /// From precomputed maps (horizon::geometry::build_constraint_maps); maps.gamma must equal d.gamma. set_time,
  /// apply and the flat-array accessors then behave as for the face maps; the data terms are dropped after the
  /// first evaluation when no face value depends on t. Throws std::invalid_argument for inconsistent arrays.
  Constraints(const Grid& g, const Domain& d, ConstraintMaps maps, double delta, double nu, int threads);
  /// Evaluates the boundary data at time t (only the first call when no data depends on t).
  void set_time(double t);
  /// Writes the Gamma values implied by u's Omega values and the data of the last set_time into u (and into
  /// `also` when not null); Lambda nodes get the gap value z = 0.
  void apply(double* u, double* also = nullptr) const;
  /// apply() without the Lambda reset, for a caller whose Lambda entries still hold 0 from the last apply().
  void apply_gamma(double* u) const;
  /// The same on a single-precision state (the float FFT steppers): values computed in double, stored rounded.
  void apply(float* u) const;
  /// The linear part only (offsets taken as 0, Lambda = 0): the maps of a homogeneous problem (mechanics'
  /// search directions).
  void apply_homogeneous(double* u) const;
  /// The same on a float field (values computed in double, stored rounded).
  void apply_homogeneous(float* u) const;
  std::size_t gamma_size() const { return maps_.gamma().size(); }
  /// Largest number of Omega nodes one Gamma value depends on.
  std::size_t max_terms() const { return maps_.max_terms(); }
  /// Gamma node gamma_nodes()[k] takes offsets()[k] + the terms of node k of flat_maps() (device backends upload
  /// them once); gap_nodes() take 0. offsets() holds the data of the last set_time.
  const std::vector<std::int64_t>& gamma_nodes() const { return maps_.gamma(); }
  const std::vector<std::int64_t>& gap_nodes() const { return gap_; }
  StencilMaps::Flat flat_maps() const { return maps_.flat(); }
  /// The Omega nodes the maps read, sorted and unique (halo exchange).
  std::vector<std::int64_t> read_nodes() const { return maps_.read_nodes(); }
  const StencilMaps& maps() const { return maps_; }
  const std::vector<double>& offsets() const { return c_; }
  /// Bytes of the maps held: the StencilMaps, the offsets (8 B per Gamma node) and the boundary data kept for
  /// set_time when values depend on t (8 B per Gamma node + 40 B per data term); the Face expressions and the
  /// volume constraint's scratch field not counted.
  std::size_t bytes() const;
  /// bytes() of Constraints(g, d, maps, ...) from the maps alone (the builder's statistics).
  static std::size_t bytes_of(const Grid& g, const ConstraintMaps& maps);
  /// Do the boundary data depend on t (set_time re-evaluates them every call)?
  bool depends_on_time() const { return time_dep_; }

 private:
  Grid g_;
  int threads_;
  double delta_, nu_;
  BoundarySpec spec_;
  std::vector<Face> faces_;  // outer then cutout faces; the ids of data terms
  std::vector<std::int64_t> gap_;
  StencilMaps maps_;
  struct Data {
    int face;
    std::array<double, 3> p;
    double coef;
  };
  std::vector<std::int64_t> dptr_;
  std::vector<Data> data_;
  std::vector<double> c_;
  std::optional<NodeFunction> volume_;
  std::vector<double> vol_;  // padded scratch for the volume constraint
  bool time_dep_ = false, evaluated_ = false;
  // Encodes the flat maps of gamma into maps_ and puts c_ and the boundary data into its node order.
  void finish(std::vector<std::int64_t> gamma, const StencilMaps::Flat& flat);
};

}  // namespace horizon::engine
