// The deck schema of `problem: mechanics`: every key with its type, default, range and meaning (docs/mechanics.md's table).
#include <limits>

#include "horizon/core/limits.hpp"
#include "horizon/core/schema.hpp"
#include "horizon/mechanics/spec.hpp"

namespace horizon::mechanics {
namespace {

using schema::Key;
using schema::Type;
constexpr double kInf = std::numeric_limits<double>::infinity();

using schema::choice;
using schema::key;
using schema::range;
using schema::required;

}  // namespace

const schema::Schema& mechanics_schema() {
  static const schema::Schema s("mechanics", {
      choice("problem", {"mechanics"}, "", "the problem type"),
      range(required("horizon", Type::number, "delta, length units (m)"), 0, kInf, true),
      range(key("threads", Type::integer, "0", "threads for FFTW and OpenMP, 0 = all CPUs (CLI --threads overrides)"), 0,
            kMaxThreads),
      choice("precision", {"double", "float"}, "double",
             "float: the force's FFT path in float (fftwf, cuFFT R2C/C2R on cuda; u, v, f, W and the energies stay "
             "double), time.integrator verlet, cpu or cuda backend"),
      choice("backend", {"auto", "cpu", "mpi", "cuda"}, "auto",
             "auto = mpi under mpirun with several ranks, else cpu; cuda = the transforms on the GPU (cuFFT, one "
             "process; the pointwise passes and the steps stay on the host; CUDA builds only)"),
      required("material", Type::map, "the peridynamic solid"),
      choice("material.model", {"bond_based", "state_based"}, "bond_based",
             "bond_based: linearised micro-elastic (PMB) solid, nu fixed (1/4 in 3D and 2D plane strain, 1/3 in 2D plane "
             "stress); state_based: linearised LPS with any nu"),
      range(required("material.E", Type::number, "Young's modulus (Pa); 1D: the axial stiffness EA"), 0, kInf, true),
      range(key("material.nu", Type::number, "", "Poisson's ratio (state_based; bond_based accepts only its fixed value)"),
            -1, 0.5, true, true),
      range(key("material.rho", Type::number, "1", "mass density (kg/m^d)"), 0, kInf, true),
      range(key("material.G0", Type::number, "", "fracture energy (J/m^2): enables fracture, lambda = 0 where W >= G0/(2 delta)"),
            0, kInf, true),
      choice("material.plane", {"stress", "strain"}, "stress", "2D: plane stress or plane strain"),
      choice("material.normalize", {"discrete", "continuum"}, "discrete",
             "moduli from the lattice moments (the discrete operator equals the Navier operator on u = x^2 e_x) or the "
             "continuum ones (the papers' constants, e.g. c = 12E/(pi delta^4) in 3D)"),
      choice("material.quadrature", {"full", "trapezoid"}, "full",
             "full: every node within the horizon at full volume; trapezoid: half volume on the horizon sphere (1D: the "
             "trapezoidal rule of problem: bar)"),
      required("domain", Type::map, "Omega and the periodic box"),
      required("domain.omega", Type::map, "the Omega box (closed)"),
      required("domain.omega.lo", Type::numbers, "lower corner, one coordinate per axis"),
      required("domain.omega.hi", Type::numbers, "upper corner"),
      key("domain.periodic", Type::boolean, "false",
          "true: domain.omega is the periodic cell itself (every node in Omega, no boundary: waves, dispersion)"),
      key("domain.box", Type::map, "", "the periodic box T (default: Omega grown by delta)"),
      required("domain.box.lo", Type::numbers, "lower corner of T"),
      required("domain.box.hi", Type::numbers, "upper corner of T"),
      key("domain.cutouts", Type::list, "", "shapes removed from Omega (holes, notches, thin cracks): free surfaces unless "
                                            "boundary.volume is given"),
      choice("domain.cutouts[].shape", {"box", "sphere", "cylinder"}, "", "the cutout's shape (sphere in 2D: a disk)"),
      key("domain.cutouts[].lo", Type::numbers, "", "box: lower corner"),
      key("domain.cutouts[].hi", Type::numbers, "", "box: upper corner"),
      key("domain.cutouts[].center", Type::numbers, "", "sphere, cylinder: centre"),
      range(key("domain.cutouts[].radius", Type::number, "", "sphere, cylinder: radius"), 0, kInf, true),
      range(key("domain.cutouts[].half_length", Type::number, "", "cylinder: half its length"), 0, kInf, true),
      choice("domain.cutouts[].axis", {"x", "y", "z"}, "z", "cylinder: its axis"),
      key("domain.cutouts[].boundary", Type::map, "", "the cutout's condition (absent: a free surface)"),
      key("domain.cutouts[].boundary.volume", Type::any, "", "[g_x, g_y, g_z]: u = g on the cutout's Gamma nodes"),
      key("domain.precracks", Type::list, "", "boxes whose Omega nodes start broken (lambda = 0): an initial crack"),
      required("domain.precracks[].lo", Type::numbers, "lower corner"),
      required("domain.precracks[].hi", Type::numbers, "upper corner"),
      key("boundary", Type::map, "", "conditions on the faces of the Omega box (absent faces are free)"),
      key("boundary.volume", Type::any, "", "[g_x, g_y, g_z]: u = g(x, y, z, t) on all of Gamma (a volume constraint)"),
      key("boundary.*", Type::map, "", "a face x-, x+, y-, y+, z-, z+: {type, value, treatment}"),
      choice("boundary.*.type", {"free", "displacement", "traction"}, "",
             "free (bonds cut), displacement (u = value: odd extension, face nodes pinned), traction (sigma n = value)"),
      key("boundary.*.value", Type::any, "", "[e_x, e_y, e_z]: u_b or t, expressions in x, y, z, t (one per axis)"),
      choice("boundary.*.treatment", {"fictitious", "body_force"}, "fictitious",
             "traction: fictitious (even extension + App. A's Neumann term from t) or body_force (PeriFast: t/delta on "
             "the Omega nodes within delta - h/2 of the face, the face itself free)"),
      required("discretization", Type::map, "the grid"),
      required("discretization.cells", Type::integers, "nodes per axis of the periodic box"),
      choice("discretization.planner", {"measure", "estimate", "patient"}, "measure", "FFTW planner effort"),
      choice("discretization.fft_size", {"exact", "friendly"}, "exact",
             "friendly: grow the box (hi side, same spacing) to node counts 2^a 3^b 5^c 7^d, FFTW's fast lengths "
             "(510 -> 512: the FFT pair 2x faster); the result equals exact's to round-off"),
      key("body_force", Type::any, "", "[b_x, b_y, b_z] (N/m^3), expressions in x, y, z, t"),
      key("initial", Type::map, "", "initial conditions (Verlet)"),
      key("initial.u", Type::any, "", "[u_x, u_y, u_z] at t = 0"),
      key("initial.v", Type::any, "", "[v_x, v_y, v_z] at t = 0"),
      key("exact", Type::any, "", "[u_x, u_y, u_z]: the exact displacement (errors in the summary), in x, y, z, t"),
      required("time", Type::map, "time integration"),
      choice("time.integrator", {"verlet", "static"}, "verlet",
             "verlet: velocity Verlet (explicit dynamics); static: F(u) + b = 0 by GMRES with a Fourier preconditioner, one "
             "solve per load step time.dt up to t_final (with material.G0: quasi-static fracture, break and re-solve)"),
      key("time.dt", Type::text, "auto", "the step (a number > 0) or auto (safety x 2/omega_max of the discrete symbol)"),
      range(key("time.t_final", Type::number, "0", "end time (s); static: the time of the data"), 0, kInf),
      range(key("time.safety", Type::number, "0.9", "fraction of the stability limit for dt: auto"), 0, 1, true),
      key("time.force_dt", Type::boolean, "false", "accept a dt above the stability limit"),
      key("solver", Type::map, "", "the static solve"),
      choice("solver.method", {"gmres", "adr"}, "gmres",
             "gmres: right-preconditioned GMRES (Fourier preconditioner); adr: adaptive dynamic relaxation (Kilic & "
             "Madenci 2010), the fallback: one force per iteration, no Krylov basis; solver.tol and "
             "solver.max_iterations apply to both"),
      range(key("solver.tol", Type::number, "1e-10", "relative residual"), 0, 1, true, true),
      range(key("solver.max_iterations", Type::integer, "3000", "total inner iterations"), 1, 1e9),
      range(key("solver.restart", Type::integer, "80", "Krylov basis size"), 1, 10000),
      key("fracture", Type::map, "", "crack measures"),
      choice("fracture.crack_axis", {"x", "y", "z"}, "x",
             "the axis a crack runs along: crack_length counts damaged runs per column along it (branches count twice)"),
      range(key("fracture.max_rounds", Type::integer, "200",
                "time.integrator static with material.G0: break-and-resolve rounds per load step at most (the solve is "
                "repeated at the same load until no node breaks)"), 1, 1e6),
      key("output", Type::map, "", "what is written, and where"),
      key("output.dir", Type::text, "out/mechanics", "the output directory (CLI --out overrides)"),
      range(key("output.every", Type::integer, "0", "fields every N steps (0: first and last only)"), 0, 1e15),
      range(key("output.interval", Type::number, "0", "fields every interval of simulated time"), 0, kInf),
      key("output.times", Type::numbers, "", "fields at these simulated times too, ascending in (0, t_final] (steps land on them)"),
      range(key("output.checkpoint_every", Type::integer, "0", "a checkpoint every N steps (0: none)"), 0, 1e15),
      range(key("output.checkpoint_interval", Type::number, "0", "a checkpoint every interval of simulated time"), 0, kInf),
      range(key("output.keep_checkpoints", Type::integer, "2", "periodic checkpoints kept (0: all)"), 0, 1e9),
      key("output.fields", Type::boolean, "true", "write fields (1D: fields_NNNNNN.csv; 2D/3D: fields.h5 + fields.xmf)"),
      range(key("output.energy_every", Type::integer, "1", "a row of energy_history.csv every N steps"), 1, 1e15),
  });
  return s;
}

}  // namespace horizon::mechanics
