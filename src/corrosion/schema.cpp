// The deck schema of `problem: corrosion`: every key with its type, default, range and meaning (docs/corrosion.md's table).
#include <limits>

#include "horizon/core/limits.hpp"
#include "horizon/core/schema.hpp"
#include "horizon/geometry/shape_schema.hpp"
#include "horizon/corrosion/spec.hpp"
#include "horizon/corrosion/stepper.hpp"

namespace horizon::corrosion {
namespace {

using schema::Key;
using schema::Type;
constexpr double kInf = std::numeric_limits<double>::infinity();

using schema::choice;
using schema::key;
using schema::range;
using schema::required;

Key positive(std::string path, std::string doc) { return range(required(std::move(path), Type::number, std::move(doc)), 0, kInf, true); }

// The keys of one sample primitive under `base` (sample.remove[] / sample.add[]).
void primitive_keys(std::vector<Key>& v, const std::string& base, const std::string& what) {
  v.push_back(key(base, Type::list, "", what));
  v.push_back(choice(base + "[].shape", {"box", "sphere", "polytope"}, "", "the primitive (open interior)"));
  v.push_back(key(base + "[].lo", Type::numbers, "", "box: lower corner, m"));
  v.push_back(key(base + "[].hi", Type::numbers, "", "box: upper corner, m"));
  v.push_back(key(base + "[].center", Type::numbers, "", "sphere: centre, m"));
  v.push_back(range(key(base + "[].radius", Type::number, "", "sphere: radius, m"), 0, kInf, true));
  v.push_back(key(base + "[].planes", Type::points, "",
                  "polytope: planes [a, b, (c,) d]: the points with a x + b y (+ c z) < d for every plane (m)"));
}

}  // namespace

const schema::Schema& corrosion_schema() {
  static const schema::Schema s = [] {
    std::vector<Key> v = {
        choice("problem", {"corrosion"}, "", "the problem type"),
        range(required("horizon", Type::number, "delta, m"), 0, kInf, true),
        range(key("threads", Type::integer, "0", "threads for FFTW and OpenMP, 0 = all CPUs (CLI --threads overrides)"),
              0, kMaxThreads),
        choice("backend", {"auto", "cpu", "mpi", "cuda"}, "auto",
               "auto = mpi under mpirun with several ranks, else cpu; cuda is refused (corrosion runs on cpu and mpi)"),
        required("corrosion", Type::map, "the model and the material (SI units)"),
        choice("corrosion.model", {"activation", "diffusion", "pitting"}, "",
               "activation: activation-controlled uniform corrosion (dissolution only; the liquid holds 0); diffusion: "
               "diffusion-controlled uniform corrosion (dissolution into all liquid + diffusion in the liquid); pitting: "
               "dissolution only into the liquid inside the sample (pits; the outer surface is passive) + diffusion"),
        positive("corrosion.K", "diffusivity of the metal ions in the liquid, m^2/s"),
        positive("corrosion.i", "corrosion current density, A/m^2 (q = i / (n F), F = 96485.33 C/mol)"),
        positive("corrosion.n", "average charge number of the dissolving metal"),
        positive("corrosion.C_sat", "saturation concentration, mol/m^3: a node with C < C_sat is liquid"),
        positive("corrosion.C_solid", "concentration of metal in the solid, mol/m^3 (> C_sat)"),
        key("corrosion.salt_layer", Type::boolean, "false",
            "a saturated liquid node (C >= C_sat) takes no dissolution (the salt layer; diffusion and pitting models)"),
        choice("corrosion.salt_model", {"binary", "capped"}, "binary",
               "binary: the authors' chi_salt, on/off per step; capped: the dissolution into a liquid node is limited so "
               "that it ends the step at C_sat at most (binary's dt -> 0 limit without its chatter; large steps)"),
        choice("corrosion.normalize", {"continuum", "discrete"}, "discrete",
               "kernel constants: continuum = the continuum moments (3D: mu_d = 9K/(2 pi delta^3 r^2), mu_c = 3q/(pi "
               "delta^3 r), the authors'; 2D 4K/(pi delta^2 r^2), q/(delta^2 r); 1D K/(delta r^2), q/(delta r)); discrete "
               "= the same moments summed on the grid (K and q exact on a flat front)"),
        range(key("corrosion.liquid_initial", Type::number, "0", "C of the liquid outside the sample at t = 0, mol/m^3"),
              0, kInf),
        required("sample", Type::map,
                 "the sample region chi_N (the solid at t = 0): box, minus remove[], plus add[]; or a shape"),
        key("sample.box", Type::map, "", "the sample's box (closed); required unless sample.shape is given"),
        required("sample.box.lo", Type::numbers, "lower corner, m (one coordinate per axis)"),
        required("sample.box.hi", Type::numbers, "upper corner, m"),
    };
    primitive_keys(v, "sample.remove", "primitives cut out of the box (applied first, in order)");
    primitive_keys(v, "sample.add", "primitives added back (applied after the removals, in order)");
    v.push_back(key("sample.shape", Type::map, "",
                    "instead of box/remove/add: the sample as a geometry-layer shape {shape: KIND, ...} (docs/geometry.md: "
                    "CSG, level sets, images, voxels, STL; closed: nodes on its surface are solid)"));
    geometry::add_shape_keys(v, "sample.shape");
    const std::vector<Key> rest = {
        key("pits", Type::map, "", "initial pits: spheres of liquid inside the sample"),
        range(key("pits.concentration", Type::number, "", "C in the pits at t = 0, mol/m^3 (default 0.9 C_sat)"), 0, kInf),
        key("pits.list", Type::list, "", "pits given one by one"),
        required("pits.list[].center", Type::numbers, "centre, m"),
        range(required("pits.list[].radius", Type::number, "radius, m"), 0, kInf, true),
        key("pits.random", Type::map, "", "reproducible random pits (a 64-bit Mersenne twister; docs/corrosion.md)"),
        range(required("pits.random.count", Type::integer, "number of pits"), 1, 1e6),
        range(key("pits.random.seed", Type::integer, "1", "the seed"), 0, 9.2e18),
        required("pits.random.lo", Type::numbers, "lower corner of the box the centres are drawn in, m"),
        required("pits.random.hi", Type::numbers, "upper corner, m"),
        required("pits.random.radius", Type::numbers, "[r_min, r_max], m"),
        key("domain", Type::map, "", "Omega (sample + liquid) and the periodic box"),
        key("domain.omega", Type::map, "", "the Omega box (default: sample.box grown by the horizon)"),
        required("domain.omega.lo", Type::numbers, "lower corner, m"),
        required("domain.omega.hi", Type::numbers, "upper corner, m"),
        key("domain.box", Type::map, "", "the periodic box T (default: Omega grown by the horizon)"),
        required("domain.box.lo", Type::numbers, "lower corner, m"),
        required("domain.box.hi", Type::numbers, "upper corner, m"),
        key("boundary", Type::map, "", "local conditions on the faces of the Omega box (fictitious nodes, FCBM App. A); "
                                       "faces not listed: dirichlet 0 (the authors')"),
        choice("boundary.mirror", {"interpolate", "nearest"}, "interpolate",
               "the fictitious nodes' mirror value: linear interpolation, or the nearest Omega node (the authors')"),
        key("boundary.*", Type::map, "", "a face (x-, x+, y-, y+, z-, z+): {type, value}"),
        choice("boundary.*.type", {"dirichlet", "neumann"}, "", "C_b (dirichlet) or grad C . n (neumann)"),
        required("boundary.*.value", Type::expression, "C_b, mol/m^3, or q_b, mol/m^4 (an expression in x, y, z, t)"),
        required("discretization", Type::map, "the grid"),
        required("discretization.cells", Type::integers, "nodes per axis of the periodic box (>= 2 each)"),
        choice("discretization.planner", {"measure", "estimate", "patient"}, "measure", "FFTW planner effort"),
        required("time", Type::map, "time integration"),
        choice("time.integrator", integrator_names(), "euler", "euler (the authors') or rkl2 (diffusion, pitting)"),
        key("time.dt", Type::text, "auto",
            "the step, s (a number > 0) or auto: euler diffusion/pitting safety x 2/rate, euler activation C_sat/beta_c "
            "(the authors' rule), adaptive rkl2 t_final; adaptive: the largest step"),
        range(required("time.t_final", Type::number, "the end time, s"), 0, kInf, true),
        range(key("time.safety", Type::number, "0.9", "fraction of the stability limit (dt auto, rkl2 stages)"), 0, 1,
              true),
        key("time.force_dt", Type::boolean, "false", "accept a forward-Euler dt above the stability limit"),
        range(key("time.rtol", Type::number, "", "rkl2: relative tolerance (adaptive steps)"), 0, kInf),
        range(key("time.atol", Type::number, "", "rkl2: absolute tolerance, mol/m^3 (default rtol x C_sat)"), 0, kInf),
        range(key("time.mask_tolerance", Type::number, "0.05",
                  "rkl2: the largest dissolution change of a solid node per step, as a fraction of the jump C_solid - "
                  "C_sat (and, binary salt layer, of C_sat for a liquid node): how far the frozen masks may lag. Given "
                  "without time.rtol, the steps follow this bound alone (up to time.dt)"),
              0, 1, true),
        range(key("time.dt_initial", Type::number, "0", "adaptive rkl2: the first trial step (0: min(dt, 1/rate))"), 0,
              kInf),
        range(key("time.stages", Type::integer, "", "fixed-step rkl2: a stage count (at least the stable one)"), 2,
              100000),
        key("probes", Type::points, "", "points in Omega; C at the nearest node every step (probes.csv)"),
        key("output", Type::map, "", "what is written, and where"),
        key("output.dir", Type::text, "out/corrosion", "the output directory (CLI --out overrides)"),
        range(key("output.every", Type::integer, "0", "fields every N accepted steps (0: first and last only)"), 0, 1e15),
        range(key("output.interval", Type::number, "0", "fields every interval of simulated time, s"), 0, kInf),
        key("output.times", Type::numbers, "", "fields at these simulated times too, s, ascending in (0, t_final] (steps land on them)"),
        range(key("output.checkpoint_every", Type::integer, "0", "a checkpoint every N accepted steps"), 0, 1e15),
        range(key("output.checkpoint_interval", Type::number, "0", "a checkpoint every interval, s"), 0, kInf),
        range(key("output.keep_checkpoints", Type::integer, "2", "periodic checkpoints kept (0: all)"), 0, 1e9),
        key("output.fields", Type::boolean, "true",
            "C, phase, t_corroded (1D: field_NNNNNN.csv; 2D/3D: fields.h5 + fields.xmf)"),
        key("output.pits", Type::boolean, "true", "per-pit depths (connected liquid regions) at every output"),
        key("output.slices", Type::boolean, "true",
            "3D, serial: slice-xy-NNNNNN.csv (z at the sample's mid-height; pitting: half a horizon below its top) and "
            "slice-xz-NNNNNN.csv (y through the sample box's centre; with pits, through the largest pit in the sample) at every "
            "output, for tools/plot_corrosion.py"),
    };
    v.insert(v.end(), rest.begin(), rest.end());
    return schema::Schema("corrosion", v);
  }();
  return s;
}

}  // namespace horizon::corrosion
