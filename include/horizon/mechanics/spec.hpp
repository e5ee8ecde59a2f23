// The validated mechanics run (`problem: mechanics`): material, geometry, boundary treatments, fracture, time, outputs.
#pragma once
#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "horizon/core/expression.hpp"
#include "horizon/core/grid.hpp"
#include "horizon/core/preflight.hpp"
#include "horizon/engine/backend.hpp"
#include "horizon/engine/domain.hpp"
#include "horizon/engine/fft.hpp"
#include "horizon/engine/krylov.hpp"

namespace horizon {
class DeckNode;
namespace schema {
class Schema;
}
}  // namespace horizon

namespace horizon::mechanics {

enum class MaterialModel { bond_based, state_based };
/// How a face of the Omega box is treated.
///   free:         no fictitious nodes; bonds reaching past the face are cut (the traction-free PD surface);
///   displacement: odd extension through fictitious nodes, u_G(x_b + d n) = 2 u_b - u(x_b - d n) per component
///                 (paper 000's EDM), and the Omega nodes on the face pinned to u_b (the bar's Dirichlet row);
///   traction:     (treatment fictitious) even extension with App. A's Neumann term, u_G = u(x_b - d n) + 2 d q,
///                 q = du/dn from t = sigma n of the matching classical solid; (treatment body_force) PeriFast's layer:
///                 a free face plus the body force t/delta on the Omega nodes within delta of it.
enum class FaceType { free, displacement, traction };
enum class TractionTreatment { fictitious, body_force };

struct FaceSpec {
  std::string name;  ///< x-, x+, y-, ...
  int axis = 0;
  int sign = 1;           ///< Omega's outward normal n = sign e_axis
  double position = 0;
  FaceType type = FaceType::free;
  TractionTreatment treatment = TractionTreatment::fictitious;
  std::vector<Expression> value;  ///< dim expressions: u_b (displacement) or t (traction), in x, y, z, t
};

struct MaterialSpec {
  MaterialModel model = MaterialModel::bond_based;
  double E = 1, nu = 0.25, rho = 1;
  std::optional<double> G0;  ///< fracture energy (J/m^2 in 3D); fracture on when set
  bool plane_strain = false; ///< 2D: plane strain (nu = 1/4 bond-based) or plane stress (nu = 1/3 bond-based)
  bool discrete_normalize = true;  ///< moduli from the lattice moments (exact on quadratics) or the continuum ones
  bool trapezoid = false;          ///< half weight for nodes exactly on the horizon sphere (1D: the bar's rule)
  // Derived (complete()): Lame constants of the matching classical solid (2D: the in-plane ones).
  double lambda = 0, mu = 0;
};

/// The lattice constants of the operator (complete()): C_ij = c omega xi_i xi_j / |xi|^2, A_i = omega xi_i,
/// omega = 1/|xi| on the horizon; the dilatation of the state-based model theta = (d/m) sum A.eta.
struct Constants {
  double c = 0;      ///< micromodulus of the C kernels, 2 mu / q
  double alpha = 0;  ///< state-based dilatation coupling d (lambda - mu) / m (0 for bond-based)
  double m = 0;      ///< weighted volume sum omega |xi|^2 dV
  double q = 0;      ///< (1/3) sum omega xi_1^4 / |xi|^2 dV
  double q_cont = 0, m_cont = 0;  ///< the continuum values of q and m
  double beta = 0;   ///< C_11 summed over the lattice (the diagonal of C * 1), N/m^(d+1) units
  double omega_max = 0;  ///< sqrt(max eigenvalue of K(k)/rho) over the periodic lattice (1/s)
};

struct TimeSpec {
  std::string integrator = "verlet";  ///< verlet | static
  double t_final = 0, dt = 0, dt_limit = 0, safety = 0.9;
  bool dt_auto = true, force_dt = false;
  engine::KrylovSettings krylov{1e-10, 2000, 60};
  std::string static_method = "gmres";  ///< solver.method: gmres | adr (adaptive dynamic relaxation)
};

struct OutputSpec {
  std::filesystem::path dir = "out/mechanics";
  std::int64_t every = 0;
  double interval = 0;
  std::vector<double> times;  ///< outputs at these simulated times too (ascending, > 0); steps land on them
  std::int64_t checkpoint_every = 0;
  double checkpoint_interval = 0;
  int keep_checkpoints = 2;
  bool fields = true;
  std::int64_t energy_every = 1;  ///< energy_history.csv row every N steps
};

/// A run of `problem: mechanics` with every value validated.
struct MechanicsSpec {
  double delta = 0;
  MaterialSpec material;
  Constants k;
  Grid grid;
  engine::DomainSpec domain;
  std::vector<bool> cutout_free;                        ///< per cutout: free surface (no volume constraint)
  std::vector<std::vector<Expression>> cutout_volume;   ///< per cutout: u = g on its Gamma nodes (empty: free)
  std::vector<FaceSpec> faces;                          ///< the 2 dim faces of the Omega box
  std::vector<Expression> volume;                       ///< boundary.volume: u = g on all Gamma (empty: faces)
  std::vector<engine::Shape> precracks;                 ///< lambda = 0 initially on the Omega nodes inside
  std::vector<Expression> body_force, initial_u, initial_v, exact;  ///< dim expressions each (exact may be empty)
  TimeSpec time;
  OutputSpec output;
  int crack_axis = 0;
  int fracture_max_rounds = 200;  ///< static with fracture: break-and-resolve rounds per load step at most
  bool periodic = false;  ///< domain.periodic: Omega is the whole periodic box
  int threads = 0;
  engine::Planner planner = engine::Planner::measure;
  engine::Precision precision = engine::Precision::f64;  ///< deck `precision` (float: the FFT path in float, serial)
  std::string backend_name = "auto";
  engine::Backend backend = engine::Backend::cpu;
  std::string deck_identity, deck_resolved;
  std::vector<std::string> warnings;
  preflight::MemoryEstimate memory;

  int dim() const { return grid.dim; }
  bool fracture() const { return material.G0.has_value(); }
  bool steady() const { return time.integrator == "static"; }
  bool state_based() const { return material.model == MaterialModel::state_based; }
  /// Thickness of the constrained layer Gamma: delta (bond-based), 2 delta (state-based: the dilatation of a Gamma node
  /// within delta of Omega reads nodes up to 2 delta out, which must carry the fictitious or constrained values).
  double layer() const { return state_based() ? 2 * delta : delta; }
  /// The critical strain energy density W_c = G0 / (2 delta) (PeriFast/Dynamics' node criterion).
  double w_critical() const { return material.G0 ? *material.G0 / (2 * delta) : 0.0; }
};

/// The deck schema of `problem: mechanics` (docs/mechanics.md's deck reference is generated from it).
const schema::Schema& mechanics_schema();

/// Reads and validates a whole mechanics deck. Throws InputError located at the offending key.
MechanicsSpec read_spec(const DeckNode& root);

/// The derived values of a spec built in code (tests): Lame constants, lattice constants, the stability limit and dt.
void complete(MechanicsSpec& s);

/// Variables of mechanics expressions: x, y, z, u (always 0), t, delta, nu (the node_variables() of the engine).
const std::vector<std::string>& mechanics_variables();

}  // namespace horizon::mechanics
