// The deck schema of `problem: diffusion`: every key with its type, default, range and meaning (docs/diffusion.md is generated from it).
#include <limits>

#include "horizon/core/limits.hpp"
#include "horizon/core/schema.hpp"
#include "horizon/diffusion/spec.hpp"
#include "horizon/diffusion/stepper.hpp"
#include "horizon/geometry/shape_schema.hpp"

namespace horizon::diffusion {
namespace {

using schema::Key;
using schema::Type;
constexpr double kInf = std::numeric_limits<double>::infinity();

using schema::choice;
using schema::key;
using schema::like;
using schema::options;
using schema::range;
using schema::required;

std::vector<std::string> time_integrators() {
  std::vector<std::string> v = integrator_names();
  return v;
}

}  // namespace

const schema::Schema& diffusion_schema() {
  static const schema::Schema s("diffusion", [] {
    std::vector<Key> keys = {
      choice("problem", {"diffusion"}, "", "the problem type"),
      range(required("diffusivity", Type::number, "nu: multiplies the whole operator (also the nonlinear one)"), 0, kInf, true),
      range(required("horizon", Type::number, "delta, length units"), 0, kInf, true),
      range(key("threads", Type::integer, "0", "threads for FFTW and OpenMP, 0 = all CPUs (more than the CPUs the process "
                                                "may use are capped to them; CLI --threads overrides)"),
            0, kMaxThreads),
      choice("precision", {"double", "float"}, "double",
             "float: fftwf transforms of the linear FFT operator, cpu backend (euler ec/vp, rk4 ec: fused steps; "
             "fixed-step rkl2 ec, adaptive bdf2 ec: float operator and preconditioner, double vectors)"),
      choice("backend", {"auto", "cpu", "mpi", "cuda"}, "auto",
             "where the fields live: auto = mpi under mpirun with several ranks, else cpu (docs/gpu.md, docs/scaling.md); "
             "CLI --backend overrides"),
      required("kernel", Type::map, "the kernel mu(|xi|), mu = 0 beyond the horizon"),
      choice("kernel.type", {"conic", "constant", "inverse_square", "expression"}, "",
             "conic c (1 - r/delta), constant c, inverse_square c 9/(2 pi delta^3 r^2) (eq. 64), expression mu(r, delta)"),
      key("kernel.c", Type::expression, "",
          "the constant c, a number or an expression in delta (e.g. 12/delta^3); absent: chosen by kernel.normalize"),
      key("kernel.mu", Type::expression, "", "mu(r, delta) of the expression kernel"),
      choice("kernel.normalize", {"continuum", "discrete"}, "discrete",
             "without kernel.c: continuum = c from the kernel's continuum second moment (the paper's constants: conic 1D "
             "12/delta^3, 2D 40/(pi delta^4), 3D 45/(pi delta^5); constant 3/delta^3, 8/(pi delta^4), 15/(2 pi delta^5); "
             "inverse_square 3D 1); discrete = c making the discrete operator's second moment 2 (nu L x^2 = 2 nu, exact on "
             "quadratics; converges to the classical solution as delta -> 0 at fixed m). An expression kernel is used as "
             "written unless normalize is given"),
      key("nonlinear", Type::map, "", "the nonlinear kernel of eq. 12: gamma = (f h' + f' h)/2 omega, omega = the kernel"),
      required("nonlinear.f", Type::expression, "f(x, y, z, u, t) of eq. 12"),
      key("nonlinear.h", Type::expression, "u", "h(x, y, z, u, t) of eq. 12"),
      required("domain", Type::map, "Omega and the periodic box"),
      required("domain.omega", Type::map,
               "Omega (closed): a box {lo, hi}, or a shape {shape: KIND, ...} (docs/geometry.md; the keys below)"),
    };
    geometry::add_shape_keys(keys, "domain.omega");
    const std::vector<Key> after_omega = {
      key("domain.box", Type::map, "",
          "the periodic box T (default: a box Omega grown by delta; a shape: its bounds grown by delta plus one spacing)"),
      required("domain.box.lo", Type::numbers, "lower corner of T"),
      required("domain.box.hi", Type::numbers, "upper corner of T"),
      choice("domain.gamma", {"layer", "complement"}, "layer",
             "Gamma: the nodes within delta of Omega (layer) or every node outside Omega (complement, the paper's 5.2)"),
      like(key("domain.cutouts", Type::list, "",
               "shapes removed from Omega (open interiors), each with the keys of domain.omega; box, sphere and "
               "cylinder inside a box Omega (or across its symmetry planes: zero-flux faces on node layers, "
               "docs/diffusion.md) keep today's rules, other shapes make Omega a shape (docs/geometry.md)"),
           "domain.omega"),
      key("domain.cutouts[].boundary", Type::map, "",
          "the cutout's conditions: faces (box: x- ... z+; cylinder: top, bottom) {type, value}, or volume"),
      key("domain.cutouts[].boundary.volume", Type::expression, "", "g(x, y, z, t) on the cutout's Gamma nodes"),
      key("domain.cutouts[].boundary.*", Type::map, "", "a face condition {type, value}"),
      choice("domain.cutouts[].boundary.*.type", {"dirichlet", "neumann"}, "", "the face's condition"),
      required("domain.cutouts[].boundary.*.value", Type::expression,
               "u_b (dirichlet) or q_b = grad u . n (neumann; n Omega's outward normal, into the cutout)"),
      required("boundary", Type::map,
               "boundary data: volume, local conditions on the faces of a box Omega, or surface/regions of any Omega"),
      choice("boundary.mirror", {"interpolate", "nearest"}, "interpolate",
             "the mirror value of the fictitious nodes: linear interpolation (the face value enters near the face) or the "
             "nearest Omega node (the paper's 3D choice)"),
      key("boundary.volume", Type::expression, "", "g(x, y, z, t) on all of Gamma (eq. 36)"),
      key("boundary.surface", Type::map, "",
          "the condition on the rest of the boundary (after boundary.regions and face keys): any Omega"),
      choice("boundary.surface.type", {"dirichlet", "neumann"}, "", "dirichlet or neumann"),
      required("boundary.surface.value", Type::expression,
               "u_b or q_b = grad u . n, over x, y, z, t, delta, nu and nx, ny, nz (Omega's outward normal at the "
               "boundary point; not together with t)"),
      key("boundary.regions", Type::list, "",
          "conditions on parts of the boundary; a boundary point takes the first region that matches it"),
      key("boundary.regions[].where", Type::expression, "",
          "a shape or face name (hole, plate.x+, x-), or an expression in x, y, z at the boundary point (nonzero selects)"),
      key("boundary.regions[].on", Type::text, "", "a shape or face name, together with an expression where"),
      choice("boundary.regions[].type", {"dirichlet", "neumann"}, "", "dirichlet or neumann"),
      required("boundary.regions[].value", Type::expression, "u_b or q_b (as boundary.surface.value)"),
      key("boundary.*", Type::map, "", "a face of the Omega box (x-, x+, y-, y+, z-, z+): {type, value}"),
      choice("boundary.*.type", {"dirichlet", "neumann"}, "", "dirichlet (A.2) or neumann (A.4, sign corrected)"),
      required("boundary.*.value", Type::expression, "u_b or q_b = grad u . n (n the outward normal of Omega)"),
      required("discretization", Type::map, "the grid"),
      required("discretization.cells", Type::integers, "nodes per axis of the periodic box (>= 2 each)"),
      choice("discretization.operator", {"fft", "direct"}, "fft",
             "fft (eqs. 30, 34) or the direct one-point quadrature (eq. 28, serial)"),
      choice("discretization.planner", {"measure", "estimate", "patient"}, "measure",
             "FFTW planner effort; wisdom cached in $XDG_CACHE_HOME/horizon (HORIZON_WISDOM_DIR, HORIZON_FFTW_WISDOM=off)"),
      key("constraint", Type::map, "", "how Gamma is imposed"),
      choice("constraint.method", {"ec", "vp"}, "ec", "embedded constraints (eq. 45) or volume penalization (eq. B.3)"),
      range(key("constraint.penalty", Type::number, "", "VP epsilon (required for vp), time units"), 0, kInf, true),
      required("time", Type::map, "time integration"),
      choice("time.integrator", time_integrators(), "euler", "the method (a row of the integrator table, docs/architecture.md)"),
      choice("time.mode", {"transient", "steady"}, "transient", "steady: solve nu L u + r = 0 at t_final"),
      key("time.dt", Type::text, "auto",
          "the step (a number > 0), or auto (explicit methods: safety x the stability limit; adaptive: t_final); "
          "adaptive: the largest step, and steps land on its multiples"),
      range(key("time.t_final", Type::number, "", "the end time (required; steady: the time of the data, default 0)"), 0,
            kInf),
      range(key("time.safety", Type::number, "0.9", "fraction of the stability limit for dt: auto"), 0, 1, true),
      key("time.force_dt", Type::boolean, "false", "accept a dt above the explicit stability limit (reported in warnings)"),
      range(key("time.rtol", Type::number, "", "relative tolerance: adaptive steps (rkl2, bdf2)"), 0, kInf),
      range(key("time.atol", Type::number, "", "absolute tolerance: adaptive steps"), 0, kInf),
      choice("time.error_norm", {"max", "rms"}, "max",
             "adaptive: the norm of the scaled local error estimate over Omega (rms: the root mean square, as CVODE)"),
      range(key("time.dt_initial", Type::number, "0", "adaptive: the first trial step (0: bdf2 1e-3 dt, rkl2 min(dt, 1/rate))"),
            0, kInf),
      range(key("time.stages", Type::integer, "", "fixed-step rkl2: a stage count (at least the stable one)"), 2, 100000),
      range(key("time.rational_degree", Type::integer, "8",
                "exponential: degree n of the CF approximation of exp (even, 2-14; error ~9.3^-n of |u|)"), 2, 14),
      choice("time.lift", {"none", "box"}, "none",
             "bdf2: box integrates v = u - W, W the exact solution of the Omega box without its cutouts (cosine/sine "
             "modes along one axis: constant Dirichlet data on that axis, zero-flux Neumann faces, u0 of that axis, "
             "nearest mirror): the initial layer of incompatible data is W's, not the steps'"),
      key("solver", Type::map, "", "GMRES of the implicit and steady solvers"),
      range(key("solver.tol", Type::number, "1e-08", "relative residual"), 0, 1, true, true),
      range(key("solver.max_iterations", Type::integer, "500", "total inner iterations per solve"), 1, 1e9),
      range(key("solver.restart", Type::integer, "40", "Krylov basis size"), 1, 10000),
      choice("solver.preconditioner", {"extended", "periodic"}, "extended",
             "the inverse of the periodic shifted operator (one FFT pair) applied to v on Omega extended to Gamma by the "
             "constraints' homogeneous map (extended: mirror images, as the operator sees them) or by 0 (periodic)"),
      key("initial", Type::expression, "0", "u0(x, y, z)"),
      key("source", Type::expression, "", "r(x, y, z, t)"),
      key("exact", Type::expression, "", "the exact solution (enables errors)"),
      key("probes", Type::points, "", "points in Omega; the nearest node (named in the summary) is recorded every step"),
      key("output", Type::map, "", "what is written, and where"),
      key("output.dir", Type::text, "out/diffusion", "the output directory (CLI --out overrides)"),
      range(key("output.every", Type::integer, "0", "fields every N accepted steps (0: first and last only)"), 0, 1e15),
      range(key("output.interval", Type::number, "0", "fields every interval of simulated time (steps land on them)"), 0, kInf),
      key("output.times", Type::numbers, "", "fields at these simulated times too, ascending in (0, t_final] (steps land on them)"),
      range(key("output.checkpoint_every", Type::integer, "0", "a checkpoint every N accepted steps (0: none)"), 0, 1e15),
      range(key("output.checkpoint_interval", Type::number, "0", "a checkpoint every interval of simulated time"), 0, kInf),
      range(key("output.keep_checkpoints", Type::integer, "2", "periodic checkpoints kept (older ones deleted; 0: all)"), 0,
            1e9),
      key("output.fields", Type::boolean, "true", "write fields (1D: field_NNNNNN.csv and a series; 2D/3D: fields.h5 + fields.xmf)"),
      key("output.slices", Type::boolean, "false", "mid-plane cross-sections as CSV at every output (serial)"),
      key("reference", Type::map, "", "the local finite-difference reference (Fig. 12; serial)"),
      choice("reference.type", {"fd"}, "", "fd: u_t = nu lap u on Omega with the deck's conditions"),
      required("reference.cells", Type::integers, "cells per axis of its cell-centred grid"),
    };
    keys.insert(keys.end(), after_omega.begin(), after_omega.end());
    return keys;
  }());
  return s;
}

}  // namespace horizon::diffusion
