// The validated corrosion run: every deck key of `problem: corrosion` checked and resolved (read_spec), or built in code.
#pragma once
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "horizon/core/grid.hpp"
#include "horizon/core/preflight.hpp"
#include "horizon/corrosion/kernels.hpp"
#include "horizon/corrosion/region.hpp"
#include "horizon/engine/backend.hpp"
#include "horizon/engine/constraints.hpp"
#include "horizon/engine/domain.hpp"
#include "horizon/engine/fft.hpp"

namespace horizon {
class DeckNode;
namespace schema {
class Schema;
}
}  // namespace horizon

namespace horizon::corrosion {

/// corrosion.model: activation = activation-controlled uniform corrosion (dissolution only, the liquid holds 0);
/// diffusion = diffusion-controlled uniform corrosion (dissolution into all the liquid + diffusion in the liquid);
/// pitting = dissolution only into the liquid inside the sample (the pits; the outer surface is passive) + diffusion.
enum class Model { activation, diffusion, pitting };
/// corrosion.salt_layer: none; binary = the authors' chi_salt (a saturated liquid node, C >= C_sat, takes no
/// dissolution in that step); capped = the dissolution into a liquid node is limited so that the step ends at C_sat at
/// most (the dt -> 0 limit of binary, without its on/off chatter: large steps stay accurate).
enum class Salt { none, binary, capped };

/// Material data, SI units.
struct Material {
  double K = 0;        ///< diffusivity of the dissolved metal ions in the liquid, m^2/s
  double i = 0;        ///< corrosion current density, A/m^2
  double n = 0;        ///< average charge number
  double C_sat = 0;    ///< saturation concentration, mol/m^3
  double C_solid = 0;  ///< concentration of metal in the solid, mol/m^3
  /// q = i / (n F): the dissolution flux, mol/(m^2 s).
  double q() const { return i / (n * kFaraday); }
};

/// Time integration (`time.*`).
struct TimeSpec {
  std::string integrator = "euler";  ///< euler | rkl2
  double t_final = 0, dt = 0;        ///< seconds; adaptive: dt is the largest step
  bool dt_auto = false;
  double dt_limit = 0;     ///< forward Euler's stability limit 2 / rate on the diffusion part (inf for activation)
  double rate = 0;         ///< spectral-radius bound of the masked diffusion operator, beta_d - min mu_d_hat (1/s)
  double safety = 0.9;
  bool force_dt = false;
  bool adaptive = false;       ///< rkl2 chooses its steps (time.rtol/atol or time.mask_tolerance given)
  bool error_control = false;  ///< ... following its error estimate (time.rtol/atol given)
  double rtol = 1e-3, atol = 0;
  double mask_tolerance = 0.05;  ///< rkl2: the largest dissolution change per step, in units of the conversion jump
  double dt_initial = 0;
  int stages = 0;          ///< fixed-step rkl2: a stage count (0: the smallest stable one)
};

/// Outputs (`output.*`).
struct OutputSpec {
  std::filesystem::path dir = "out/corrosion";
  std::int64_t every = 0;
  double interval = 0;
  std::vector<double> times;  ///< outputs at these simulated times too (ascending, > 0); steps land on them
  std::int64_t checkpoint_every = 0;
  double checkpoint_interval = 0;
  int keep_checkpoints = 2;
  bool fields = true;
  bool pits = true;    ///< per-pit depths (connected components) at every output (pitting)
  bool slices = true;  ///< 3D serial: mid-plane CSV slices at every output
};

/// A run of `problem: corrosion` with every value validated.
struct CorrosionSpec {
  Model model = Model::activation;
  Material mat;
  double delta = 0;
  Normalize normalize = Normalize::discrete;
  Salt salt = Salt::none;
  Kernels kernels;            ///< the constants chosen by normalize
  double beta_d = 0, beta_c = 0;  ///< grid sums of mu_d and mu_c (1/s and mol/(m^3 s))
  double liquid_initial = 0;  ///< C of the liquid outside the sample at t = 0, mol/m^3
  Region sample;
  std::vector<Pit> pits;
  double pit_concentration = 0;  ///< C in the initial pits, mol/m^3 (default 0.9 C_sat, the authors')
  Grid grid;
  engine::DomainSpec domain;  ///< Omega: the box of sample + liquid; Gamma by the layer rule
  engine::BoundarySpec boundary;
  engine::Planner planner = engine::Planner::measure;
  TimeSpec time;
  std::vector<std::array<double, 3>> probes;
  OutputSpec output;
  int threads = 0;
  std::string backend_name = "auto";
  engine::Backend backend = engine::Backend::cpu;
  std::string deck_identity, deck_resolved;
  std::vector<std::string> warnings;
  preflight::MemoryEstimate memory;

  bool diffuses() const { return model != Model::activation; }
  /// The axis along which pit depth is measured (the last one: z in 3D); depth = top of the sample minus the deepest
  /// liquid node below it.
  int depth_axis() const { return grid.dim - 1; }
};

/// The deck schema of `problem: corrosion` (docs/corrosion.md's deck reference is generated from it).
const schema::Schema& corrosion_schema();

/// Reads and validates a whole corrosion deck. Throws InputError located at the offending key.
CorrosionSpec read_spec(const DeckNode& root);

/// The values read_spec derives, for a spec built in code: kernel constants (normalize), beta_d/beta_c, the rate and
/// dt_limit, dt when dt_auto, the identity strings when empty.
void complete(CorrosionSpec& s);

/// The spectral-radius bound beta_d - min over k of the discrete symbol of mu_d (1/s), and the FFT-free grid sums.
double diffusion_rate(const Grid& g, const Kernels& k);

}  // namespace horizon::corrosion
