// Diffusion preflight: grid-size limits (int64 index arithmetic, FFTW int dimensions) and the memory model of a run.
#pragma once
#include "horizon/diffusion/common.hpp"
#include <array>
#include <cstdint>
#include <string>

#include "horizon/core/preflight.hpp"
#include "horizon/engine/domain.hpp"
#include "horizon/core/grid.hpp"

namespace horizon::diffusion {

/// Why `g` cannot be run ("" when it can): every FFTW plan dimension (N_x, N_y, N_z and the padded r2c row
/// 2 (N_x/2 + 1)) must fit FFTW's int sizes, and the padded element count times 64 bytes must fit int64 (so every
/// index and byte count of the code stays exact). Cheap: no allocation, no loop over nodes.
std::string grid_limit_problem(const Grid& g);

/// Node counts without building the domain: [0] nodes in the Omega box (cutouts ignored: an upper bound),
/// [1] nodes in the box grown by `delta` minus [0] (the Gamma layer), or every other node when `gamma_complement`.
/// `delta` in length units.
std::array<std::int64_t, 2> estimate_omega_gamma(const Grid& g, const DomainSpec& s, double delta);

/// What the memory of one serial diffusion run depends on; every field is known once the deck is read.
struct MemoryModel {
  Grid grid;
  std::string integrator = "euler";  ///< euler | rk4 | rkl2 | cn | backward_euler | bdf2 | steady
  bool direct = false;               ///< discretization.operator: direct
  bool serial = true;                ///< not the mpi backend (the EC system transforms its field in place)
  bool fused = false;                ///< the fused linear FFT stepper (euler/rk4, fft, linear)
  bool f32 = false;                  ///< precision: float (fused stepper, or the float EC operator)
  bool vp = false;                   ///< constraint.method: vp
  bool nonlinear = false;            ///< nonlinear: {f, h}
  bool nonlinear_same = false;       ///< f and h are the same expression (2 convolutions instead of 4)
  bool f_identity = false, h_identity = false;  ///< f = u / h = u (no evaluated array)
  bool source = false, exact = false;
  bool volume_bc = false;            ///< boundary.volume (a padded scratch in the constraints)
  bool interpolate = true;           ///< boundary.mirror: interpolate (2 terms per Gamma node) or nearest (1)
  bool bc_time = false;              ///< some face value depends on t (the constraints keep their data terms)
  int krylov_restart = 40;           ///< solver.restart (GMRES vectors)
  int rational_degree = 8;           ///< exponential: time.rational_degree (its per-pole vectors)
  bool adaptive = false;             ///< time.rtol/atol (adaptive rkl2/bdf2: error-estimate and start vectors)
  bool lift = false;                 ///< time.lift: box (a 4-byte layer index per Omega node)
  double delta = 0;                  ///< horizon, length units (direct operator stencil)
  std::int64_t omega = 0, gamma = 0;  ///< node counts, estimate_omega_gamma()
  bool gamma_complement = false;     ///< domain.gamma: complement (no dilation FFTs while building the domain)
  bool fields = true, slices = false;
  bool checkpoints = false;          ///< output.checkpoint_every > 0
  std::int64_t fd_cells = 0;         ///< reference: fd grid cells (0: none)
  /// A shape-defined Omega (diffusion::GeometryDomain): the bytes per Gamma node of its fictitious-node maps
  /// (measured after the build; before it, the figures of docs/geometry.md for the dimension, mirror and condition
  /// types), its classification mask (1 byte per node while building) and the phi / region output caches.
  bool geometry = false;
  double map_bytes_per_gamma = 0;
};

/// Estimated peak resident memory of the run, bytes: the largest of (a) reading the deck (stability bound:
/// the kernel spectrum), (b) building the domain (dilation FFTs), (c) building the stepper (kernel spectrum,
/// plans) and (d) the time loop (state, scratch, stepper buffers, Krylov vectors, output packing), plus the
/// process itself and the FFTW plans. docs/reliability.md gives the formula and its measured accuracy.
preflight::MemoryEstimate estimate_memory(const MemoryModel& m);

}  // namespace horizon::diffusion
