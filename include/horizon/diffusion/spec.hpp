// The validated diffusion run: every deck key of `problem: diffusion` checked and resolved (read_spec), or built in code.
#pragma once
#include "horizon/diffusion/common.hpp"

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "horizon/core/expression.hpp"
#include "horizon/core/preflight.hpp"
#include "horizon/engine/backend.hpp"
#include "horizon/engine/constraints.hpp"
#include "horizon/engine/domain.hpp"
#include "horizon/engine/fft.hpp"
#include "horizon/engine/krylov.hpp"
#include "horizon/diffusion/geometry_domain.hpp"
#include "horizon/diffusion/kernel.hpp"
#include "horizon/diffusion/operator.hpp"

namespace horizon {
class DeckNode;
namespace schema {
class Schema;
}
}  // namespace horizon

namespace horizon::diffusion {

enum class ConstraintMethod { ec, vp };

/// When the run loop writes fields and checkpoints (steps and simulated time; both may be set).
struct OutputSpec {
  std::filesystem::path dir = "out/diffusion";
  std::int64_t every = 0;             ///< fields every N accepted steps (0: none between the first and the last)
  double interval = 0;                ///< fields every `interval` of simulated time (0: none); steps land on them
  std::vector<double> times;          ///< fields at these simulated times too (ascending, > 0); steps land on them
  std::int64_t checkpoint_every = 0;  ///< checkpoint every N accepted steps (0: none)
  double checkpoint_interval = 0;     ///< checkpoint every interval of simulated time (0: none)
  int keep_checkpoints = 2;           ///< periodic checkpoints kept (older ones deleted; 0: keep all)
  bool fields = true, slices = false;
};

/// The time-integration settings (`time.*`, `solver.*`).
struct TimeSpec {
  std::string integrator = "euler";  ///< a row of integrator_table(); "steady" for time.mode: steady
  double t_final = 0;                ///< time units
  double dt = 0;                     ///< fixed step; adaptive: the largest step (steps land on multiples of it)
  bool dt_auto = false;              ///< time.dt: auto (dt = safety x dt_limit for explicit methods)
  double dt_limit = 0;               ///< the explicit stability limit stability / rate of euler/rk4 (time units)
  double rate = 0;                   ///< spectral-radius bound of the semi-discrete operator (1/time)
  double safety = 0.9;
  bool force_dt = false;
  bool adaptive = false;             ///< time.rtol/atol given
  double rtol = 1e-4, atol = 1e-6, dt_initial = 0;
  std::string error_norm = "max";    ///< adaptive: max | rms of the scaled local error over Omega
  int stages = 0;                    ///< rkl2: fixed stage count (0: smallest stable)
  int rational_degree = 8;           ///< exponential: degree n of the CF approximation of exp (2, 4, ..., 14)
  std::string lift = "none";         ///< bdf2: none | box (BoxLift: the exact solution of the box without cutouts)
  /// solver.preconditioner: extended (the periodic inverse applied to v extended to Gamma by the homogeneous
  /// constraints, E_0 v) or periodic (v extended by 0, the earlier preconditioner).
  bool pc_extended = true;
  KrylovSettings krylov;
};

/// A run of `problem: diffusion` with every value validated. read_spec() builds it from a deck; tests, benchmarks and the
/// Python API may build one in code and call validate() (the same checks).
struct DiffusionSpec {
  double nu = 1, delta = 0;
  Kernel kernel{KernelType::conic, 1.0};
  std::optional<Expression> kernel_mu;  ///< kernel.mu of the expression kernel
  std::string normalize = "continuum";  ///< kernel.normalize: continuum | discrete (or "given" when kernel.c is set)
  std::optional<NonlinearSpec> nonlinear;
  Expression initial{"0", node_variables()};
  std::optional<Expression> source, exact;
  Grid grid;
  DomainSpec domain;      ///< a box Omega; with `geometry`: Omega's bounding box only (mid-planes, estimates)
  BoundarySpec boundary;  ///< a box Omega's conditions (unused with `geometry`)
  /// Omega given by geometry (shapes, images, voxels, STL; boundary.surface/regions): classified and mapped by
  /// read_spec; null for today's box decks, which keep the engine's build_domain and face constraints.
  std::shared_ptr<GeometryDomain> geometry;
  bool direct = false;
  Planner planner = Planner::measure;
  Precision precision = Precision::f64;
  ConstraintMethod method = ConstraintMethod::ec;
  double penalty = 0;  ///< VP epsilon (time units)
  TimeSpec time;
  std::vector<std::array<double, 3>> probes;
  OutputSpec output;
  std::optional<std::array<std::int64_t, 3>> fd_cells;  ///< reference: {type: fd, cells}
  int threads = 0;                                       ///< 0: all cores
  std::string backend_name = "auto";                     ///< deck `backend` (auto | cpu | mpi | cuda)
  engine::Backend backend = engine::Backend::cpu;        ///< resolved for this process's job
  std::string deck_identity;  ///< resolved deck without output/reference/backend/t_final (checkpoint identity)
  std::string deck_resolved;  ///< the same with time.t_final (the key-by-key restart comparison)
  std::vector<std::string> warnings;  ///< reported in summary.json (e.g. a forced dt above the limit)
  preflight::MemoryEstimate memory;

  bool steady() const { return time.integrator == "steady"; }
  /// The fused linear FFT step applies: linear fft operator, euler/rk4 (float: ec or euler vp).
  bool fused() const;
};

/// The deck schema of `problem: diffusion` (docs/diffusion.md's deck reference is generated from it).
const schema::Schema& diffusion_schema();

/// Reads and validates a whole diffusion deck (schema, ranges, cross-key rules, expressions evaluated on the grid,
/// geometry, backend capabilities, memory). Throws InputError located at the offending key. Computes nothing beyond
/// validation (kernel sums and the discrete symbol for the stability limit).
DiffusionSpec read_spec(const DeckNode& root);

/// The values read_spec derives, for a spec built in code (tests, benchmarks, Python): time.rate and time.dt_limit
/// (the nonlinear factor max|f| max|h| with u0), time.dt when time.dt_auto, deck_identity when empty. Throws
/// std::invalid_argument when the rate is not finite.
void complete(DiffusionSpec& s);

/// Why this spec cannot run on its backend ("" when it can): the capabilities of the integrator table and the backend.
std::string backend_problem(const DiffusionSpec& s, int ranks);

}  // namespace horizon::diffusion
