// The discretised mechanics problem on a decomposition: domain, fictitious-node maps per component, pinned nodes, loads, operator.
#pragma once
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "horizon/engine/constraints.hpp"
#include "horizon/engine/decomposition.hpp"
#include "horizon/engine/domain.hpp"
#include "horizon/engine/fft.hpp"
#include "horizon/engine/node_function.hpp"
#include "horizon/engine/stepper.hpp"
#include "horizon/mechanics/operator.hpp"
#include "horizon/mechanics/spec.hpp"

namespace horizon::mechanics {

/// The state of a mechanics run: displacement u, velocity v, force density f = F(u) (+ body force b), the node mask
/// lambda (1 bonded, 0 void or broken), the strain energy density W, and the energy ledger. Field arrays are padded
/// arrays of the decomposition's local grid.
struct State {
  std::array<engine::AlignedBuffer, 3> u, v, f, b;
  engine::AlignedBuffer lambda, W;
  double kinetic = 0, elastic = 0, fracture = 0, external_work = 0, shadow = 0;
  std::int64_t broken_nodes = 0;  ///< Omega nodes whose lambda went 1 -> 0 during the run
  bool has_force = false;         ///< f holds F(u) for the current u and lambda
  Fields uf() { return {u[0].data(), u[1].data(), u[2].data()}; }
  ConstFields uc() const { return {u[0].data(), u[1].data(), u[2].data()}; }
  Fields ff() { return {f[0].data(), f[1].data(), f[2].data()}; }
};

/// Everything the steppers act on, built once from a validated spec (the analogue of diffusion::DiffusionSystem).
/// Boundary treatments per component: displacement faces by the odd extension (engine::Constraints Dirichlet maps) with
/// the Omega nodes on the face pinned to u_b; fictitious traction faces by the even extension (Neumann maps) whose data
/// q = du/dn comes from t = sigma n, plus the tangential-derivative coupling terms of sigma n (central differences along
/// the face at the first Omega layer; at edges and corners the nearest Omega node of the face); volume constraints u = g on Gamma.
class System {
 public:
  System(const MechanicsSpec& spec, std::unique_ptr<engine::Decomposition> decomposition, int threads);
  ~System();

  const MechanicsSpec& spec() const { return spec_; }
  const engine::Decomposition& decomposition() const { return *decomp_; }
  const Grid& local() const { return decomp_->local(); }
  std::int64_t offset() const { return decomp_->offset(); }
  const engine::Domain& domain() const { return domain_; }
  const engine::Reduction& reduction() const { return decomp_->reduction(); }
  Operator& op() { return *op_; }
  int threads() const { return threads_; }
  int dim() const { return spec_.dim(); }
  /// Omega nodes that are not pinned: the unknowns of the static solve and the nodes the Verlet steps move.
  const std::vector<std::int64_t>& free_nodes() const { return free_; }
  const std::vector<std::int64_t>& pinned_nodes() const { return pinned_; }
  /// Omega nodes over all ranks.
  std::int64_t omega_count() const { return omega_count_; }
  /// Are there Gamma or pinned nodes (on any rank)? Then the elastic energy is sum_Omega dV W (the bonds to fictitious
  /// nodes included), not -1/2 sum u.f.
  bool constrained() const { return constrained_; }

  /// The initial mask lambda0: 1 on Omega and the kept Gamma nodes, 0 on void nodes and pre-cracks.
  void initial_mask(double* lambda) const;
  /// Sets the boundary data at time t (maps, pinned values, body force).
  void set_time(double t);
  /// u on Gamma from u on Omega (all components, halo exchange first) and the pinned nodes; Lambda = 0 (skipped when
  /// `lambda_zero`: the caller wrote nothing there since the last constrain, as the Verlet kicks over free nodes).
  void constrain(const Fields& u, bool lambda_zero = false);
  /// The same without the data (c = 0, pinned = 0): the homogeneous part, for the static solve.
  void constrain_homogeneous(const Fields& u);
  /// Body force density at the last set_time (local padded arrays, Omega entries), traction layers included. When no
  /// load depends on t the arrays are filled on the first call only (they must be the same arrays every call).
  void body_force(const Fields& b);
  bool has_body_force() const { return has_body_; }
  /// Does the body force (expressions or traction layers) depend on t? If not, body_force() fills it once.
  bool body_force_depends_on_time() const { return body_time_dep_; }
  /// x, y, z of a local padded index.
  std::array<double, 3> point(std::int64_t n) const;
  /// summary.json `step_cost` (as diffusion's): the halo exchange's traffic (collective: sums over the ranks) and the
  /// seconds in transforms.
  nlohmann::json step_cost() const;

 private:
  void reclassify();
  void build_coupling();
  void apply_coupling(const Fields& u) const;

  const MechanicsSpec& spec_;
  std::unique_ptr<engine::Decomposition> decomp_;
  int threads_;
  engine::Domain domain_;
  std::vector<std::unique_ptr<engine::Constraints>> cons_;
  std::unique_ptr<engine::Exchange> exchange_;
  std::vector<std::int64_t> free_, pinned_;
  std::vector<int> pinned_face_;
  std::vector<std::array<double, 3>> pinned_value_;
  struct Term {
    std::int64_t gamma;  // local index written
    int comp;            // component written
    std::int64_t node;   // local index read
    int from;            // component read
    double w;
  };
  std::vector<Term> coupling_;
  std::vector<std::unique_ptr<engine::NodeFunction>> body_;
  std::vector<std::int64_t> layer_nodes_;
  std::vector<std::array<double, 3>> layer_force_;  // traction / delta per layer node (at the last set_time)
  std::vector<int> layer_face_;
  bool has_body_ = false, body_time_dep_ = false, body_ready_ = false, data_time_dep_ = false;
  double t_ = -1;
  std::unique_ptr<Operator> op_;
  std::int64_t omega_count_ = 0;
  bool constrained_ = false;
};

std::unique_ptr<engine::Decomposition> make_decomposition(const MechanicsSpec& spec);

/// The mechanics stepper contract: BasicStepper over the State.
using Stepper = engine::BasicStepper<State*>;

/// Velocity Verlet (kick-drift-kick) with fracture: v += dt/2 a; u += dt v; constraints at t + dt; f = F(u; lambda)
/// (with fracture: W(u; lambda), lambda = 0 where W >= W_c, and F, W again with the new lambda); v += dt/2 a;
/// a = (f + b)/rho. Records kinetic, elastic (sum dV W, or -1/2 sum dV u.f without fracture), fracture (the drop of
/// the elastic energy at fixed u when lambda changes) and the Verlet shadow energy K + U - dt^2/(8 rho) sum dV |f|^2,
/// which velocity Verlet conserves exactly for a linear force (to round-off times steps).
std::unique_ptr<Stepper> make_verlet_stepper(System& sys);
/// The static solve F(u) + b = 0 on the free Omega nodes: right-preconditioned GMRES with the Fourier preconditioner
/// (K(k) + kappa0)^-1 of the periodic lattice (one step from 0 to t_final).
std::unique_ptr<Stepper> make_static_stepper(System& sys);

/// Energies of a state over the Omega nodes: kinetic sum dV rho |v|^2 / 2 and the elastic energy: sum dV W for a
/// constrained system (recomputes f and W), else -1/2 sum dV u.f (f = F(u) current).
std::array<double, 2> energies(System& sys, State& st);

}  // namespace horizon::mechanics
