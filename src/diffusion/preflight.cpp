// Diffusion preflight: grid-size limits and the memory model (counts the buffers each stepper and output allocates).
#include "horizon/diffusion/preflight.hpp"
#include "horizon/diffusion/stepper.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <vector>

namespace horizon::diffusion {

std::string grid_limit_problem(const Grid& g) {
  const char* axes = "xyz";
  for (int a = 0; a < g.dim; ++a)
    if (g.cells[a] > INT_MAX)
      return fmt::format("cells[{}] = {} ({}) exceeds {}, the largest transform size FFTW's plan API takes (int)", a,
                         g.cells[a], axes[a], INT_MAX);
  // The in-place r2c row (FFTW's padded last dimension) is an int too.
  if (2 * (g.cells[0] / 2 + 1) > INT_MAX)
    return fmt::format("the padded r2c row 2 (N_x/2 + 1) = {} exceeds FFTW's int sizes ({})", 2 * (g.cells[0] / 2 + 1),
                       INT_MAX);
  // Padded element count and bytes of up to 8 such arrays of doubles in int64 (all index arithmetic is int64).
  std::int64_t p = 2 * (g.cells[0] / 2 + 1), bytes = 0;
  bool overflow = false;
  for (int a = 1; a < g.dim; ++a) overflow = overflow || __builtin_mul_overflow(p, g.cells[a], &p);
  overflow = overflow || __builtin_mul_overflow(p, std::int64_t(64), &bytes);
  if (overflow) {
    double e = 2.0 * double(g.cells[0] / 2 + 1);
    for (int a = 1; a < g.dim; ++a) e *= double(g.cells[a]);
    return fmt::format("the padded grid has {:.3g} nodes: its index and byte arithmetic (8-byte values) would overflow "
                       "64-bit integers", e);
  }
  return {};
}

namespace {

// Nodes x_i = lo + i h (i = 0..n-1) with a <= x_i <= b (tolerance 1e-9 h), clipped to the axis.
std::int64_t nodes_in(const Grid& g, int axis, double a, double b) {
  const double h = g.spacing[axis], x0 = g.lo[axis], tol = 1e-9;
  double first = std::ceil((a - x0) / h - tol), last = std::floor((b - x0) / h + tol);
  first = std::max(first, 0.0);
  last = std::min(last, double(g.cells[axis] - 1));
  return last >= first ? std::int64_t(last - first) + 1 : 0;
}

}  // namespace

std::array<std::int64_t, 2> estimate_omega_gamma(const Grid& g, const DomainSpec& s, double delta) {
  std::int64_t omega = 1, grown = 1;
  for (int a = 0; a < g.dim; ++a) {
    omega *= nodes_in(g, a, s.omega_lo[a], s.omega_hi[a]);
    grown *= nodes_in(g, a, s.omega_lo[a] - delta, s.omega_hi[a] + delta);
  }
  const std::int64_t gamma = s.gamma_complement ? g.nodes() - omega : std::max<std::int64_t>(grown - omega, 0);
  return {omega, gamma};
}

// The operator's and the stepper's buffers of the time loop (added to `loop`), the extra bytes held only while they
// are built (`ctor_extra`); returns the number of FFT plan pairs alive in the time loop.
int add_stepper_buffers(const MemoryModel& m, preflight::MemoryEstimate& loop, double& ctor_extra) {
  const Grid& g = m.grid;
  const double P = double(g.padded_size()), S = double(g.spectral_size()), O = double(m.omega);
  const double G = double(m.gamma), L = std::max(0.0, double(g.nodes()) - O - G);
  const double pad = 8 * P, spec = 8 * S, symbol = pad + spec;
  const double rows = double(g.cells[1] * g.cells[2]);
  const bool advanced = m.integrator != "euler" && m.integrator != "rk4";
  const bool implicit = advanced && m.integrator != "rkl2";  // cn, backward_euler, bdf2, steady: GMRES + preconditioner
  const bool rk4 = m.integrator == "rk4";
  int plans = 0;
  auto fft_operator = [&](preflight::MemoryEstimate& e) {
    if (m.f32) {  // the float operator of the EC system: float transform buffer and multiplier
      // The transform buffer is the EC system's float field (EcSystem::field_f()).
      e.add("FFT operator, float (float field transformed in place, kernel spectrum)", 4 * P + 4 * S);
      ctor_extra = std::max(ctor_extra, symbol);
      ++plans;
      return;
    }
    double b = pad + spec;  // plan buffer + spectral multiplier
    if (m.nonlinear) {
      b += (m.f_identity ? 0.0 : pad) + (m.nonlinear_same || m.h_identity ? 0.0 : pad) + (m.nonlinear_same ? 2 : 4) * pad;
    }
    e.add("FFT operator (plan buffer, kernel spectrum" + std::string(m.nonlinear ? ", nonlinear convolutions)" : ")"), b);
    ctor_extra = std::max(ctor_extra, symbol);
    ++plans;
  };
  auto direct_operator = [&](preflight::MemoryEstimate& e) {
    double vol = 1;
    for (int a = 0; a < g.dim; ++a) vol *= m.delta / g.spacing[a];
    const double stencil = (g.dim == 1 ? 2.0 : g.dim == 2 ? M_PI : 4.0 * M_PI / 3.0) * vol;
    const double ext = 8 * (double(g.cells[0]) + 2 * std::floor(m.delta / g.spacing[0])) * rows;
    double b = 32 * stencil + (m.nonlinear ? 4 : 1) * ext + (m.nonlinear ? 2 * pad : 0.0);
    e.add("direct operator (stencil, halo rows)", b);
    ctor_extra = std::max(ctor_extra, pad);  // the sampled kernel
  };
  if (m.fused) {
    const double t = m.f32 ? 4.0 : 8.0;  // bytes per value of the transform
    double b = t * S;                     // real multiplier
    if (m.f32 || rk4) b += t * P;         // own transform buffer (the double Euler step transforms u in place)
    if (rk4) b += t * P;                  // accumulator
    if (m.f32 && rk4) b += t * P;         // float base copy
    if (m.source) b += pad;
    if (m.vp) b += 16 * G + 8 * L;
    b += 32 * rows;  // spans
    loop.add(fmt::format("fused {} {} stepper (transform buffers, multiplier)", m.integrator, m.f32 ? "float" : "double"), b);
    // Built with its transform buffer (released by the double Euler step); float samples the kernel in double.
    ctor_extra = (!m.f32 && !rk4 ? t * P : 0.0) + (m.f32 ? symbol : 0.0);
    ++plans;
  } else if (!advanced) {
    if (m.direct) direct_operator(loop);
    else fft_operator(loop);
    loop.add(fmt::format("{} stepper (L u, source{}{})", m.integrator, rk4 ? ", RK4 stage and accumulator" : "",
                         m.vp ? ", penalty" : ""),
             2 * pad + (rk4 ? 2 * pad : 0.0) + (m.vp ? pad : 0.0));
  } else {
    if (m.direct) direct_operator(loop);
    else fft_operator(loop);
    if (m.f32 && m.adaptive && !m.lift) {  // float bdf2: the explicit start and the forcing in double (lifted: float)
      loop.add("FFT operator, double (explicit start, forcing)", pad + spec);
      ++plans;
    }
    if (m.serial && !m.direct && !m.nonlinear)  // L U in place of U
      loop.add("EC system (U = L U in place, r, g0; cached forcing)", 3 * pad + 8 * O);
    else
      loop.add("EC system (U, L U, r, g0; cached forcing)", 4 * pad + 8 * O);
    const bool expo = m.integrator == "exponential";
    if (expo) {  // two spectra (the in-place real arrays serially), eigenvalues; with MPI two field arrays
      loop.add("complex-shift preconditioner (two spectra, eigenvalues)",
               2 * std::max(2 * spec, pad) + spec + (m.serial ? 0.0 : 2 * pad));
      ctor_extra = std::max(ctor_extra, symbol);
      ++plans;
    } else if (implicit) {
      if (m.f32)
        loop.add("periodic preconditioner, float transforms (plan buffer, symbol, multipliers, eigenvalues)",
                 4 * P + 3 * spec + 4 * S);
      else
        loop.add("periodic preconditioner (plan buffer, symbol, multiplier, eigenvalues)", pad + 3 * spec);
      ctor_extra = std::max(ctor_extra, symbol);
      ++plans;
    }
    // The stepper's |Omega| vectors: the integrator table's row (the stepper allocates exactly these).
    const IntegratorInfo& row = integrator_info(m.integrator);
    const double vectors = expo ? 5.0 + m.rational_degree  // x, F(0), result, the complex rhs; per pole its solution
                                : m.adaptive ? row.omega_vectors_adaptive : row.omega_vectors;
    loop.add(fmt::format("{} vectors ({} x |Omega|)", m.integrator, vectors), vectors * 8 * O);
    // The layer of each Omega node, and the D terms of the cutouts' Gamma nodes (EcSystem::set_lift: 24 B per node,
    // 12 B per term), counted as 6 B per Gamma node of the box (the 128^3 cube: 53,382 nodes and 108,056 terms,
    // 2.6 MB, against 492,660 Gamma nodes); the flat copy of the maps they are read from lives during the build.
    if (m.lift) {
      loop.add("time.lift: box (the layer of each Omega node, the cutouts' D terms)", 4 * O + 6 * G);
      ctor_extra = std::max(ctor_extra, 40 * G);
    }
    // GMRES keeps, for the whole run, the basis vectors it has used (restart + 1 at most) and its work vectors. With
    // the periodic FFT preconditioner a time step's solve takes a few iterations, counted as min(restart, 10) + 3; the
    // steady solve from a flat start takes more: min(restart, 30) + 3 (docs/reliability.md).
    if (expo) {  // GMRES on 2 |Omega| values (Re, Im); cold solves fill the basis (44 iterations on the 128^3 cube)
      const int kept = m.krylov_restart + 3;
      loop.add(fmt::format("GMRES basis and work vectors ({} x 2 |Omega|)", kept), double(kept) * 16 * O);
    } else if (implicit) {
      const int kept = std::min(m.krylov_restart, m.integrator == "steady" ? 30 : 10) + 3;
      loop.add(fmt::format("GMRES basis and work vectors ({} x |Omega|)", kept), double(kept) * 8 * O);
    }
  }

  return plans;
}

// Output transients (one at a time), bytes: HDF5 packing of a field, error/difference fields, the checkpoint packing,
// text for 1D fields and slices (about 2 x 100 bytes per value: the stream and its copy).
double output_transient_bytes(const MemoryModel& m) {
  const Grid& g = m.grid;
  const double N = double(g.nodes()), pad = 8 * double(g.padded_size());
  const double MiB = 1024.0 * 1024.0;
  double output = m.checkpoints ? 8 * N + std::min(8 * N, 8 * MiB) : 0.0;  // packed u + an HDF5 chunk (checksum)
  // HDF5 writes the padded arrays through its 1 MiB conversion buffer; the error and fd difference fields are arrays.
  if (m.fields) output = std::max(output, 1 * MiB + (m.exact ? pad : 0.0) + (m.fd_cells > 0 ? pad : 0.0));
  if (m.fields && g.dim == 1) output = std::max(output, 1 * MiB + 200 * N);  // 1D: the CSV text and the series
  if (m.slices && g.dim > 1) {
    const double plane = double(g.cells[0]) * double(std::max(g.cells[1], g.cells[2]));
    output = std::max(output, 200 * plane * (g.dim == 3 ? 2 : 1));
  }
  return output;
}

preflight::MemoryEstimate estimate_memory(const MemoryModel& m) {
  const Grid& g = m.grid;
  const double P = double(g.padded_size()), S = double(g.spectral_size()), N = double(g.nodes());
  const double O = double(m.omega), G = double(m.gamma), L = std::max(0.0, N - O - G);
  const double pad = 8 * P, spec = 8 * S;  // one padded double array; one double per spectral coefficient
  const double MiB = 1024.0 * 1024.0;

  // The process itself (code, libraries, OpenMP and HDF5 state, thread stacks) and the FFTW plans (twiddles and
  // buffers), measured on this code base (docs/reliability.md).
  // The CUDA build pages in cuFFT and cudart at start, the MPI build OpenMPI (peak RSS of the 64^3 Euler run: 42.7
  // and 45.3 MiB against 34.9 MiB in the default build).
#if defined(HORIZON_WITH_CUDA)
  const double linked = 7.7 * MiB;
#elif defined(HORIZON_WITH_MPI)
  const double linked = 10.4 * MiB;
#else
  const double linked = 0;
#endif
  const double base = 19 * MiB + linked;
  // Kernel spectrum (kernel_symbol: a padded buffer + the spectral vector) while reading the deck and building
  // operators, steppers and preconditioners.
  const double symbol = pad + spec;

  // Domain: node kinds (1 byte per padded node), the three index lists (8 bytes per node, sized exactly).
  const double domain = P + 8 * N;
  // Building it: the dilation (ball and mask, transformed in place) for the layer rule.
  const double domain_build = P + (m.gamma_complement ? 0.0 : 2 * pad) + (m.geometry ? N : 0.0);
  // Constraints: copies of the Gamma/Lambda lists; per Gamma node its offset, term pointer and affine terms (index +
  // weight, 16 bytes each; about 2.1 per node with the interpolating mirror, 1 with the nearest, measured), plus
  // 8 bytes the allocator keeps of the freed build arrays; time-dependent data keep their data terms (40 bytes each)
  // and pointers. boundary.volume: offsets, pointers and a padded scratch instead.
  const double terms = m.interpolate ? 2.1 : 1.0;
  double constraints = m.volume_bc ? 8 * (G + L) + 16 * G + pad
                                   : 8 * (G + L) + G * (24 + 16 * terms) + (m.bc_time ? G * (8 + 40 * terms) : 0.0);
  // A shape-defined Omega: the maps at their bytes per Gamma node, and the region id of each Gamma node.
  if (m.geometry && !m.volume_bc) constraints = 8 * (G + L) + G * (m.map_bytes_per_gamma + 2);

  // Stepper (and operator) buffers in the time loop, and the extra bytes held only while it is built.
  preflight::MemoryEstimate loop;
  double ctor_extra = 0;
  const int plans = add_stepper_buffers(m, loop, ctor_extra);
  const double stepper_bytes = loop.bytes();
  const double plan_bytes = plans * (1 * MiB + 0.02 * pad);

  // The run loop's own arrays.
  loop.add(m.exact ? "state u and the exact-solution array (2 padded arrays)" : "state u (1 padded array)",
           (m.exact ? 2 : 1) * pad);
  loop.add("domain (node kinds, node lists)", domain);
  loop.add(m.geometry && !m.volume_bc
               ? fmt::format("fictitious-node maps ({:.0f} B per Gamma node)", m.map_bytes_per_gamma)
               : std::string("constraints"),
           constraints);
  if (m.geometry && m.fields) loop.add("geometry output (phi, 4 bytes per node)", 4 * N);
  if (m.fd_cells > 0) loop.add("fd reference", double(m.fd_cells) * (57 + 16 * g.dim) + pad);
  loop.add("output packing (transient)", output_transient_bytes(m));
  loop.add("FFTW plans", plan_bytes);
  loop.add("process (code, libraries, threads)", base);
  loop.phase = "time loop";

  // The other phases, before the loop's arrays exist.
  const double setup = domain + constraints + stepper_bytes + ctor_extra + plan_bytes + base;
  const double building_domain = domain_build + (m.gamma_complement ? 0.0 : 2 * MiB + 0.04 * pad) + base;
  const double reading = symbol + (m.nonlinear ? 3 * pad : 0.0) + base;
  preflight::MemoryEstimate best = loop;
  auto consider = [&](double bytes, const std::string& phase, const std::string& what) {
    if (bytes <= best.bytes()) return;
    best = preflight::MemoryEstimate{};
    best.phase = phase;
    best.add(what, bytes - base);
    best.add("process (code, libraries, threads)", base);
  };
  consider(setup, "setup (building the stepper)", "domain, constraints, stepper buffers and the kernel spectrum");
  consider(building_domain, "setup (building the domain)", "node kinds, mask, dilation buffers");
  consider(reading, "deck validation (stability bound)", "kernel spectrum");
  best.finish();
  return best;
}

}  // namespace horizon::diffusion
