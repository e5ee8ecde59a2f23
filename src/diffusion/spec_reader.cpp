// Deck -> DiffusionSpec: the schema-driven reader of `problem: diffusion`, with its cross-key rules and input checks.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "horizon/engine/node_function.hpp"
#include "horizon/engine/output_section.hpp"

#include "horizon/core/deck.hpp"
#include "horizon/core/errors.hpp"
#include "horizon/core/parallel.hpp"
#include "horizon/core/schema.hpp"
#include "horizon/core/text.hpp"
#include "horizon/diffusion/box_lift.hpp"
#include "horizon/diffusion/device_plan.hpp"
#include "horizon/diffusion/explicit_stepper.hpp"
#include "horizon/diffusion/preflight.hpp"
#include "horizon/diffusion/rkl2.hpp"
#include "horizon/diffusion/spec.hpp"
#include "horizon/diffusion/stepper.hpp"
#include "spec_checks.hpp"
#include "spec_geometry.hpp"

namespace horizon::diffusion {
namespace {

const char* kAxes = "xyz";

/// The largest number of time steps a run may take (t_final / dt); more is refused as an input error.
constexpr double kMaxSteps = 1e12;

Expression node_expr(const DeckNode& n, const std::string& key) { return read_expression(n, key, node_variables(), n.scalar_text(key)); }

std::array<double, 3> read_point(const DeckNode& n, const std::string& key, int dim) {
  std::vector<double> v = n.numbers(key);
  if (int(v.size()) != dim) n.fail_at(key, fmt::format("expected {} coordinates (one per axis), got {}", dim, v.size()));
  std::array<double, 3> p{0, 0, 0};
  for (int a = 0; a < dim; ++a) p[a] = v[std::size_t(a)];
  return p;
}

void read_face(const DeckNode& node, const std::string& key, Face& f) {
  DeckNode e = node.child(key);
  if (!e.is_map()) e.fail("expected {type: dirichlet|neumann, value: ...}");
  f.name = key;
  f.type = e.choice("type") == "dirichlet" ? BcType::dirichlet : BcType::neumann;
  f.value = node_expr(e, "value");
}

// discretization.cells and the periodic box: the grid.
void read_grid(const DeckNode& root, DiffusionSpec& s) {
  DeckNode disc = root.child("discretization");
  std::vector<long long> cells = disc.integers("cells");
  if (cells.empty() || cells.size() > 3) disc.fail_at("cells", "expected 1 to 3 entries, one per axis");
  const int dim = int(cells.size());
  for (std::size_t a = 0; a < cells.size(); ++a)
    if (cells[a] < 2) disc.fail_at("cells", fmt::format("cells[{}] = {}: at least 2 nodes per axis", a, cells[a]));
  Grid lim;  // index arithmetic and FFTW's int sizes, before anything is sized by the grid
  lim.dim = dim;
  for (int a = 0; a < dim; ++a) lim.cells[a] = cells[std::size_t(a)];
  if (auto why = grid_limit_problem(lim); !why.empty())
    disc.fail_at("cells", fmt::format("cells [{}]: {}", fmt::join(cells, ", "), why));
  s.direct = disc.choice("operator") == "direct";
  s.planner = parse_planner(disc.choice("planner"));

  DeckNode dom = root.child("domain");
  const bool shaped = uses_geometry(root);
  std::array<bool, 3> bounded{true, true, true};
  if (shaped) {  // a shape: its bounds stand in for the Omega box (mid-planes, estimates, the default box)
    const geometry::Aabb b = read_geometry_shape(root, dim, s);
    for (int a = 0; a < dim; ++a) {
      bounded[a] = std::isfinite(b.lo[a]) && std::isfinite(b.hi[a]);
      s.domain.omega_lo[a] = b.lo[a];
      s.domain.omega_hi[a] = b.hi[a];
    }
  } else {
    DeckNode om = dom.child("omega");
    s.domain.omega_lo = read_point(om, "lo", dim);
    s.domain.omega_hi = read_point(om, "hi", dim);
    for (int a = 0; a < dim; ++a)
      if (!(s.domain.omega_hi[a] > s.domain.omega_lo[a])) om.fail_at("hi", fmt::format("hi[{}] must exceed lo[{}]", a, a));
  }
  std::array<double, 3> blo{}, bhi{};
  if (auto b = dom.optional_child("box")) {
    blo = read_point(*b, "lo", dim);
    bhi = read_point(*b, "hi", dim);
  } else {
    for (int a = 0; a < dim; ++a) {
      if (!bounded[a])
        dom.fail_at("omega", fmt::format("this Omega is unbounded along {}: give the periodic box domain.box", kAxes[a]));
      // A shape: grown by delta plus one spacing h = (extent + 2 delta) / (cells - 2), so that the two Gamma layers of
      // an axis never share the box's end node line (docs/geometry.md); a box keeps today's Omega grown by delta.
      const double extra = shaped ? (s.domain.omega_hi[a] - s.domain.omega_lo[a] + 2 * s.delta) /
                                          double(std::max<long long>(cells[std::size_t(a)] - 2, 1))
                                    : 0.0;
      blo[a] = s.domain.omega_lo[a] - s.delta - extra;
      bhi[a] = s.domain.omega_hi[a] + s.delta + extra;
    }
    DeckNode bx = dom.section("box");
    bx.set_resolved("lo", YAML::Node(std::vector<double>(blo.begin(), blo.begin() + dim)));
    bx.set_resolved("hi", YAML::Node(std::vector<double>(bhi.begin(), bhi.begin() + dim)));
  }
  s.domain.gamma_complement = dom.choice("gamma") == "complement";
  Grid& g = s.grid;
  g.dim = dim;
  for (int a = 0; a < dim; ++a) {
    const double L = bhi[a] - blo[a];
    if (!(L > 0)) dom.fail_at("box", fmt::format("box hi[{}] must exceed lo[{}]", a, a));
    g.cells[a] = cells[std::size_t(a)];
    g.lo[a] = blo[a];
    g.spacing[a] = L / double(cells[std::size_t(a)]);
    if (s.delta < g.spacing[a] * (1 - 1e-12))
      root.fail_at("horizon", fmt::format("horizon {} is not resolved on axis {}: smaller than the spacing {} "
                                          "(increase discretization.cells)", s.delta, kAxes[a], g.spacing[a]));
    if (2 * s.delta >= L)
      root.fail_at("horizon", fmt::format("horizon {} is wider than the periodic box allows on axis {} "
                                          "(box length {}: need 2 delta < length)", s.delta, kAxes[a], L));
    const double tol = 1e-9 * g.spacing[a];
    if (shaped) {  // the shape's nodes are checked by the classification (at domain.omega); clip the bounds
      s.domain.omega_lo[a] = std::max(s.domain.omega_lo[a], blo[a]);
      s.domain.omega_hi[a] = std::min(s.domain.omega_hi[a], bhi[a]);
      continue;
    }
    if (s.domain.omega_lo[a] - s.delta < blo[a] - tol || s.domain.omega_hi[a] + s.delta > bhi[a] + tol)
      root.fail_at("horizon", fmt::format("horizon {} is wider than the box allows on axis {}: Omega grown by the "
                                          "horizon, [{}, {}], must lie in the box [{}, {}]", s.delta, kAxes[a],
                                          s.domain.omega_lo[a] - s.delta, s.domain.omega_hi[a] + s.delta, blo[a], bhi[a]));
  }
}

// One cutout's shape and its face conditions (or volume constraint).
void read_cutout(const DeckNode& c, int dim, DiffusionSpec& s) {
  Shape sh;
  const std::string shape = c.choice("shape", {"box", "sphere", "cylinder"});
  std::vector<Face> faces;
  std::vector<std::string> names;
  if (shape == "box") {
    sh.type = Shape::Type::box;
    sh.lo = read_point(c, "lo", dim);
    sh.hi = read_point(c, "hi", dim);
    for (int a = 0; a < dim; ++a) {
      if (!(sh.hi[a] > sh.lo[a])) c.fail_at("hi", fmt::format("hi[{}] = {} must exceed lo[{}] = {}", a, sh.hi[a], a, sh.lo[a]));
      names.push_back(fmt::format("{}-", kAxes[a]));
      names.push_back(fmt::format("{}+", kAxes[a]));
    }
  } else if (shape == "sphere") {
    sh.type = Shape::Type::sphere;
    sh.center = read_point(c, "center", dim);
    sh.radius = c.number("radius");
  } else {
    sh.type = Shape::Type::cylinder;
    if (dim != 3) c.fail_at("shape", "a cylinder needs a 3D deck");
    sh.center = read_point(c, "center", dim);
    sh.radius = c.number("radius");
    sh.half_length = c.number("half_length");
    const std::string ax = c.choice("axis", {"x", "y", "z"}, "z");
    sh.axis = ax == "x" ? 0 : ax == "y" ? 1 : 2;
    names = {"top", "bottom"};
  }
  std::optional<Expression> cut_volume;
  if (auto bc = c.optional_child("boundary")) {
    if (bc->has("volume")) {  // g on this cutout's Gamma nodes (any shape; the only choice for a sphere)
      cut_volume = node_expr(*bc, "volume");
      for (const auto& key : bc->keys())
        if (key != "volume") bc->fail_at(key, "give this cutout either boundary.volume or face conditions, not both");
    }
    for (const auto& key : bc->keys()) {
      if (key == "volume") continue;
      if (std::find(names.begin(), names.end(), key) == names.end()) {
        std::string why = shape == "cylinder" && key == "side"
                              ? "the lateral face of a cylinder cutout cannot carry a local condition "
                                "(paper 5.3; its Gamma nodes take the nearer of top/bottom)"
                              : fmt::format("a {} cutout has no face '{}' (faces: {})", shape, key,
                                            names.empty() ? std::string("none") : fmt::format("{}", fmt::join(names, ", ")));
        bc->fail_at(key, why + (shape == "sphere" ? " (a sphere takes boundary: {volume: EXPR})" : ""));
      }
      Face f;
      read_face(*bc, key, f);
      if (shape == "box") {
        const int a = int(std::string(kAxes).find(key[0]));
        f.axis = a;
        const bool lo = key[1] == '-';
        f.position = lo ? sh.lo[a] : sh.hi[a];
        f.sign = lo ? +1 : -1;  // Omega's outward normal points into the cutout
      } else {
        f.axis = sh.axis;
        const bool top = key == "top";
        f.position = sh.center[sh.axis] + (top ? sh.half_length : -sh.half_length);
        f.sign = top ? -1 : +1;
      }
      faces.push_back(std::move(f));
    }
  }
  s.domain.cutouts.push_back(sh);
  s.boundary.cutout_faces.push_back(std::move(faces));
  s.boundary.cutout_volume.push_back(std::move(cut_volume));
}

// Every cutout inside the Omega box, or across a symmetry plane of it (check_cutout_geometry), once the faces are read.
void check_cutouts(const DeckNode& dom, const DiffusionSpec& s) {
  for (std::size_t c = 0; c < s.domain.cutouts.size(); ++c)
    check_cutout_geometry(dom.child("cutouts").at(c), s.grid.dim, c, s.domain.cutouts[c], s);
}

// boundary.*: the volume constraint, or the faces of the Omega box; then every cutout's conditions complete.
void read_boundary(const DeckNode& root, DiffusionSpec& s) {
  if (s.geometry) {
    s.geometry->gamma_complement = s.domain.gamma_complement;
    read_geometry_boundary(root, s);
    return;
  }
  const int dim = s.grid.dim;
  DeckNode dom = root.child("domain");
  if (auto cuts = dom.optional_child("cutouts")) {
    if (!cuts->is_sequence()) cuts->fail("expected a list of shapes");
    for (std::size_t i = 0; i < cuts->size(); ++i) read_cutout(cuts->at(i), dim, s);
  }
  DeckNode bnd = root.child("boundary");
  if (!bnd.is_map()) bnd.fail("expected a map: volume: EXPR, or face conditions x-, x+, ...");
  s.boundary.mirror = bnd.choice("mirror") == "nearest" ? Mirror::nearest : Mirror::interpolate;
  std::vector<std::string> outer;
  for (int a = 0; a < dim; ++a) {
    outer.push_back(fmt::format("{}-", kAxes[a]));
    outer.push_back(fmt::format("{}+", kAxes[a]));
  }
  if (bnd.has("volume")) {
    s.boundary.volume = node_expr(bnd, "volume");
    for (const auto& key : bnd.keys())
      if (key != "volume" && key != "mirror")
        bnd.fail_at(key, "give either boundary.volume (g on all of Gamma) or local face conditions, not both");
    for (std::size_t c = 0; c < s.boundary.cutout_faces.size(); ++c)
      if (!s.boundary.cutout_faces[c].empty() || s.boundary.cutout_volume[c])
        dom.fail_at("cutouts", "cutout conditions cannot be combined with boundary.volume (which already covers all of "
                               "Gamma, the cutouts' nodes included)");
    check_cutouts(dom, s);
    return;
  }
  for (const auto& key : bnd.keys()) {
    if (key == "mirror") continue;
    if (std::find(outer.begin(), outer.end(), key) == outer.end())
      bnd.fail_at(key, fmt::format("no face '{}' in a {}D deck (faces: {}, or volume)", key, dim, fmt::join(outer, ", ")));
  }
  for (const auto& key : outer) {
    if (!bnd.has(key)) bnd.fail_at(key, "missing boundary condition for this face of Omega (or give boundary.volume)");
    Face f;
    read_face(bnd, key, f);
    f.axis = int(std::string(kAxes).find(key[0]));
    const bool lo = key[1] == '-';
    f.position = lo ? s.domain.omega_lo[f.axis] : s.domain.omega_hi[f.axis];
    f.sign = lo ? -1 : +1;
    s.boundary.outer.push_back(std::move(f));
  }
  check_cutouts(dom, s);
  for (std::size_t c = 0; c < s.domain.cutouts.size(); ++c) {
    const Shape& sh = s.domain.cutouts[c];
    const std::size_t need = sh.type == Shape::Type::box ? std::size_t(2 * dim) : sh.type == Shape::Type::cylinder ? 2 : 0;
    if (s.boundary.cutout_volume[c]) continue;
    if (sh.type == Shape::Type::sphere)
      dom.fail_at("cutouts", fmt::format("cutout {} is a sphere: local conditions on curved faces are not supported; "
                                         "give it a volume constraint (boundary: {{volume: EXPR}}) or use "
                                         "boundary.volume for all of Gamma", c));
    if (s.boundary.cutout_faces[c].size() != need)
      dom.fail_at("cutouts", fmt::format("cutout {} needs a condition on each of its {} faces (boundary: ...)", c, need));
  }
}

// The kernel and its constant (kernel.c, or kernel.normalize), and the nonlinear factors.
void read_kernel(const DeckNode& root, DiffusionSpec& s) {
  DeckNode k = root.child("kernel");
  const std::string kt = k.choice("type");
  const KernelType type = kt == "conic" ? KernelType::conic : kt == "constant" ? KernelType::constant
                        : kt == "inverse_square" ? KernelType::inverse_square : KernelType::expression;
  if (type == KernelType::expression) {
    Expression mu = read_expression(k, "mu", {"r", "delta"}, k.scalar_text("mu"));
    if (k.has("c")) k.fail_at("c", "kernel.c applies to conic, constant and inverse_square; write the constant into mu");
    s.kernel = Kernel(type, s.delta, 1.0, mu);
    s.kernel_mu = mu;
    s.normalize = "given";
    if (k.has("normalize")) s.normalize = k.choice("normalize");  // applied in finish_kernel
  } else if (k.has("c")) {
    if (k.has("normalize"))
      k.fail_at("normalize", "kernel.c sets the constant and kernel.normalize chooses it: give one of them");
    Expression c = read_expression(k, "c", {"delta"}, k.scalar_text("c"));
    const double cv = c({s.delta});
    if (!std::isfinite(cv) || cv <= 0) k.fail_at("c", fmt::format("kernel constant c = {}: expected > 0", cv));
    s.kernel = Kernel(type, s.delta, cv);
    s.normalize = "given";
  } else {
    s.normalize = k.choice("normalize");  // the constant is computed after the memory preflight (finish_kernel)
    s.kernel = Kernel(type, s.delta, 1.0);
  }
  if (auto nl = root.optional_child("nonlinear")) s.nonlinear = NonlinearSpec{node_expr(*nl, "f"), node_expr(*nl, "h")};
  s.initial = node_expr(root, "initial");
  if (root.has("source")) s.source = node_expr(root, "source");
  if (root.has("exact")) s.exact = node_expr(root, "exact");
}

std::int64_t step_count(const DeckNode& tm, double t_final, double dt) {
  const double n = std::ceil(t_final / dt - 1e-9);
  if (!(n <= kMaxSteps))
    tm.fail_at("dt", fmt::format("t_final / dt = {:.3g} / {:.3g} = {:.3g} steps: more than the {:.0e} a run may take "
                                 "(increase time.dt or reduce time.t_final)",
                                 t_final, dt, n, kMaxSteps));
  return std::max<std::int64_t>(1, std::int64_t(n));
}

// time.dt: the step (auto: from the stability limit, or t_final for adaptive steps) and its limits.
void read_step(const DeckNode& tm, DiffusionSpec& s, const IntegratorInfo& info) {
  TimeSpec& t = s.time;
  const std::string dt_text = tm.scalar_text("dt");
  t.dt_auto = dt_text == "auto";
  const bool explicit_rk = info.kind == IntegratorKind::explicit_rk;
  if (s.steady()) {
    t.dt = t.t_final;
  } else if (t.dt_auto) {
    if (explicit_rk) {
      t.dt = t.safety * t.dt_limit;
    } else if (t.adaptive || t.integrator == "exponential") {  // exponential: one exact jump to t_final
      t.dt = t.t_final;
    } else {
      tm.fail_at("dt", fmt::format("{} needs a step time.dt (it is not limited by the explicit stability bound {:.6g}); "
                                   "or give time.rtol/atol with bdf2 or rkl2 (then dt is the largest step, auto = t_final)",
                                   t.integrator, t.dt_limit));
    }
    tm.set_resolved("dt", YAML::Node(t.dt));
  } else {
    char* end = nullptr;
    t.dt = std::strtod(dt_text.c_str(), &end);
    if (end == dt_text.c_str() || *end != '\0' || !std::isfinite(t.dt) || !(t.dt > 0))
      tm.fail_at("dt", fmt::format("expected a number > 0 or auto, got '{}'", dt_text));
    if (explicit_rk && t.dt > t.dt_limit) {
      if (!t.force_dt)
        tm.fail_at("dt", fmt::format("dt = {} is above the stability limit {:.6g} of {} for this kernel and grid "
                                     "(dt nu (beta^N - min mu_hat) <= {}); use a smaller dt, dt: auto, or time.force_dt: true",
                                     t.dt, t.dt_limit, t.integrator == "euler" ? "forward Euler" : "RK4", info.stability));
      s.warnings.push_back(fmt::format("time.dt = {:.6g} is {:.3g} x the stability limit {:.6g} of {} (time.force_dt): "
                                       "the run is unstable unless the unstable modes are absent",
                                       t.dt, t.dt / t.dt_limit, t.dt_limit, t.integrator));
    }
  }
  if (t.integrator == "rkl2" && !t.adaptive && !s.steady()) {  // s ~ sqrt(2 rate dt): refuse absurd stage counts at dt
    const double st = (-1.0 + std::sqrt(9.0 + 8.0 * t.rate * t.dt / t.safety)) / 2.0;
    if (!(st <= double(kMaxRkl2Stages)))
      tm.fail_at("dt", fmt::format("rkl2 at dt = {:.3g} would need {:.3g} stages per step (more than {}): use a "
                                   "smaller time.dt, an implicit integrator, or time.rtol for adaptive steps",
                                   t.dt, st, kMaxRkl2Stages));
  }
  if (tm.has("stages")) {
    if (t.integrator != "rkl2") tm.fail_at("stages", "time.stages applies to time.integrator: rkl2 only");
    if (t.adaptive) tm.fail_at("stages", "time.stages applies to fixed-step rkl2 (adaptive steps pick s per step)");
    t.stages = int(tm.integer("stages"));
    const int smin = rkl2_stages(t.rate, t.dt, t.safety);
    if (t.stages < smin)
      tm.fail_at("stages", fmt::format("time.stages = {} is below the {} stages RKL2 needs for stability at dt = {} "
                                       "(rate dt / safety <= (s^2 + s - 2)/2)", t.stages, smin, t.dt));
  }
  if (!s.steady()) step_count(tm, t.t_final, t.dt);
}

// time.rational_degree and the exponential integrator's conditions (linear EC system with data constant in time).
void read_rational(const DeckNode& tm, DiffusionSpec& s) {
  TimeSpec& t = s.time;
  if (t.integrator != "exponential") {
    if (tm.has("rational_degree"))
      tm.fail_at("rational_degree", "time.rational_degree applies to time.integrator: exponential only");
    return;
  }
  t.rational_degree = int(tm.integer("rational_degree"));
  if (t.rational_degree % 2 != 0)
    tm.fail_at("rational_degree", fmt::format("expected an even degree 2, 4, ..., 14, got {}", t.rational_degree));
  const std::string dep = s.source && !s.source->independent_of("t") ? "source" : boundary_time_dependence(s, true);
  if (!dep.empty())
    tm.fail_at("integrator", fmt::format("time.integrator: exponential solves x' = J x + F(0) exactly for data constant "
                                         "in time, but {} depends on t: use bdf2 or rkl2", dep));
}

// time.*, solver.*, constraint.*: the integrator, its step and the stability limit.
void read_time(const DeckNode& root, DiffusionSpec& s) {
  DeckNode con = root.section("constraint");
  s.method = con.choice("method") == "ec" ? ConstraintMethod::ec : ConstraintMethod::vp;
  if (s.method == ConstraintMethod::vp) {
    if (!con.has("penalty")) con.fail_at("penalty", "constraint.method vp needs constraint.penalty (epsilon > 0)");
    s.penalty = con.number("penalty");
  } else if (con.has("penalty")) {
    con.fail_at("penalty", "constraint.penalty applies only to constraint.method: vp");
  }
  DeckNode tm = root.child("time");
  TimeSpec& t = s.time;
  t.integrator = tm.choice("integrator");
  if (tm.choice("mode") == "steady") {
    if (tm.has("integrator") && t.integrator != "euler")
      tm.fail_at("integrator", "time.mode: steady solves for the steady state: leave time.integrator out");
    t.integrator = "steady";
  }
  const IntegratorInfo& info = integrator_info(t.integrator);
  t.t_final = s.steady() ? (tm.has("t_final") ? tm.number("t_final") : 0.0) : tm.number("t_final");
  if (!s.steady() && !(t.t_final > 0)) tm.fail_at("t_final", "expected t_final > 0");
  if (s.steady() && !tm.has("t_final")) tm.set_resolved("t_final", YAML::Node(0.0));
  DeckNode sol = root.section("solver");  // Krylov settings of the implicit and steady solvers
  t.krylov.tol = sol.number("tol");
  t.krylov.max_iterations = int(sol.integer("max_iterations"));
  t.krylov.restart = int(sol.integer("restart"));
  t.pc_extended = sol.choice("preconditioner") == "extended";
  t.adaptive = tm.has("rtol") || tm.has("atol");
  if (t.adaptive) {
    if (!info.adaptive)
      tm.fail_at(tm.has("rtol") ? "rtol" : "atol", "time.rtol/atol (adaptive steps) need time.integrator: bdf2 or rkl2");
    t.rtol = tm.has("rtol") ? tm.number("rtol") : 1e-4;
    t.atol = tm.has("atol") ? tm.number("atol") : 1e-6;
    tm.set_resolved("rtol", YAML::Node(t.rtol));
    tm.set_resolved("atol", YAML::Node(t.atol));
    if (t.rtol + t.atol <= 0) tm.fail_at("rtol", "expected rtol >= 0, atol >= 0, not both 0");
    t.dt_initial = tm.number("dt_initial");
    t.error_norm = tm.choice("error_norm");
  } else if (tm.has("dt_initial") || tm.has("error_norm")) {
    if (tm.has("error_norm")) tm.fail_at("error_norm", "time.error_norm applies to adaptive steps (time.rtol/atol)");
    tm.fail_at("dt_initial", "time.dt_initial applies to adaptive steps (time.rtol/atol)");
  }
  t.force_dt = tm.boolean("force_dt");
  t.safety = tm.number("safety");
  if (s.method == ConstraintMethod::vp && !info.vp)
    con.fail_at("method", fmt::format("time.integrator {} supports constraint.method: ec only", t.integrator));
  if (!info.nonlinear && s.nonlinear)
    root.fail_at("nonlinear", fmt::format("{} needs the linear operator (use rkl2, rk4 or euler for a nonlinear kernel)",
                                          t.integrator));
  read_rational(tm, s);
  t.lift = tm.choice("lift");
  if (t.lift == "box") {
    if (t.integrator != "bdf2") tm.fail_at("lift", "box applies to time.integrator: bdf2 only");
    if (const std::string why = BoxLift::unsupported(s); !why.empty())
      tm.fail_at("lift", "box needs " + why);
  }
}

// The kernel constant of kernel.normalize, then the stability rate and the step: work proportional to the grid,
// done after the memory preflight.
void finish_kernel_and_step(const DeckNode& root, DiffusionSpec& s) {
  DeckNode k = root.child("kernel");
  const KernelType type = s.kernel.type();
  if (type == KernelType::expression) {
    if (s.normalize == "discrete") {
      const Kernel unit(type, s.delta, 1.0, s.kernel_mu);
      const double m = discrete_second_moment(s.grid, unit);
      if (!(m > 0) || !std::isfinite(m))
        k.fail_at("mu", fmt::format("the kernel's discrete second moment is {}: it cannot be normalised", m));
      s.kernel = Kernel(type, s.delta, 2.0 / m, s.kernel_mu);
    }
  } else if (s.normalize != "given") {
    s.kernel = Kernel(type, s.delta, normalization_constant(type, s.normalize, s.grid, s.delta, k));
  }
  TimeSpec& t = s.time;
  const IntegratorInfo& info = integrator_info(t.integrator);
  t.rate = stability_rate(root, s);
  t.dt_limit = (info.stability > 0 ? info.stability : 2.0) / t.rate;
  read_step(root.child("time"), s, info);
}

// The outputs and the probes (which must sit on Omega nodes).
void read_outputs(const DeckNode& root, DiffusionSpec& s) {
  const int dim = s.grid.dim;
  if (auto pr = root.optional_child("probes")) {
    if (!pr->is_sequence()) pr->fail("expected a list of points, e.g. [[0.5], [0.2]]");
    for (std::size_t i = 0; i < pr->size(); ++i) {
      DeckNode p = pr->at(i);
      if (!p.is_sequence() || int(p.size()) != dim) p.fail(fmt::format("expected a point with {} coordinates", dim));
      std::array<double, 3> x{0, 0, 0};
      for (int a = 0; a < dim; ++a) {
        x[a] = p.at(std::size_t(a)).as_number();
        if (x[a] < s.grid.lo[a] || x[a] > s.grid.lo[a] + double(s.grid.cells[a]) * s.grid.spacing[a])
          p.fail(fmt::format("probe outside the box on axis {}", kAxes[a]));
      }
      check_probe(p, i, x, s);
      s.probes.push_back(x);
    }
    pr->mark_all_known();
  }
  DeckNode out = root.section("output");
  engine::read_output_section(out, s.output, s.time.t_final);
  s.output.slices = out.boolean("slices");
  if (auto ref = root.optional_child("reference")) {  // the local finite-difference reference (Fig. 12)
    ref->choice("type");
    std::vector<long long> rc = ref->integers("cells");
    if (int(rc.size()) != dim) ref->fail_at("cells", fmt::format("expected {} entries, one per axis", dim));
    std::array<std::int64_t, 3> fc{1, 1, 1};
    for (int a = 0; a < dim; ++a) {
      if (rc[std::size_t(a)] < 2) ref->fail_at("cells", "at least 2 cells per axis");
      fc[std::size_t(a)] = rc[std::size_t(a)];
    }
    if (s.boundary.volume) ref->fail_at("type", "the fd reference needs local face conditions (boundary.x- ...), not boundary.volume");
    if (s.geometry) ref->fail_at("type", "the fd reference needs a box Omega with face conditions (not a shape-defined Omega)");
    if (s.source || s.nonlinear) ref->fail_at("type", "the fd reference solves u_t = nu lap u: no source, no nonlinear kernel");
    s.fd_cells = fc;
  }
}

// precision: float through the EC system (float operator and preconditioner transforms, double vectors) where it
// pays: fixed-step rkl2 (every stage in float) and adaptive bdf2 (its explicit start, whose error estimate sees float
// noise, in double; the GMRES solves, stopped at a tenth of the predictor's residual, in float). Not the fixed-step
// implicit integrators or the steady solve: GMRES to solver.tol (1e-8) against a float operator takes 1.3-1.7x the
// iterations of double (64^3 cube, docs/benchmarks.md).
bool float_ec_system(const DiffusionSpec& s) {
  if (s.direct || s.nonlinear || s.method != ConstraintMethod::ec || s.steady()) return false;
  return (s.time.integrator == "rkl2" && !s.time.adaptive) || (s.time.integrator == "bdf2" && s.time.adaptive);
}

// backend: resolved for this job, then every capability the run needs checked.
void read_backend(const DeckNode& root, DiffusionSpec& s) {
  s.backend_name = root.choice("backend");
  std::string why;
  s.backend = engine::resolve_backend(s.backend_name, parallel::size(), why);
  if (why.empty()) why = backend_problem(s, parallel::size());
  if (!why.empty()) root.fail_at("backend", fmt::format("backend {} ({}): {}", s.backend_name,
                                                        engine::backend_name(s.backend), why));
  if (s.precision == Precision::f32 && s.time.integrator == "rkl2" && s.time.adaptive)
    root.fail_at("precision", "precision: float with adaptive rkl2 (time.rtol/atol): its error estimate differences "
                              "F(y) h-scaled, where float rounding (about 1e-7 of nu beta max|u|) swamps the tolerances; "
                              "use fixed steps, time.integrator: bdf2 (float solves after a double start) or "
                              "precision: double");
  if (s.precision == Precision::f32 && !s.fused() && !float_ec_system(s))
    root.fail_at("precision", "precision: float is available for the linear FFT operator with time.integrator euler "
                              "(constraint ec or vp), rk4 (ec), rkl2 with fixed steps (ec) or adaptive bdf2 (ec, "
                              "time.rtol/atol); not for cn, backward_euler, fixed-step bdf2 or the steady solve (GMRES "
                              "to solver.tol against a float operator costs more than it saves), the direct operator "
                              "or a nonlinear kernel; use precision: double here");
}

// The identity a checkpoint is checked against: the resolved deck without its output settings, and without
// time.t_final (a restart may continue to a later time; not in steady mode, where it is the time of the data).
void identity(const DeckNode& root, DiffusionSpec& s) {
  YAML::Node id = YAML::Clone(root.yaml());
  id.remove("output");
  id.remove("reference");  // does not change u
  id.remove("backend");    // a checkpoint moves between backends
  s.deck_resolved = YAML::Dump(id);
  if (!s.steady() && id["time"].IsMap()) id["time"].remove("t_final");
  s.deck_identity = YAML::Dump(id);
}

}  // namespace

void complete(DiffusionSpec& s) {
  double factor = 1;
  if (s.nonlinear) {
    NodeFunction u0(s.initial, s.grid, s.delta, s.nu, 1);
    NodeFunction f(s.nonlinear->f, s.grid, s.delta, s.nu, 1), h(s.nonlinear->h, s.grid, s.delta, s.nu, 1);
    std::vector<double> u(std::size_t(s.grid.padded_size())), fv(u.size()), hv(u.size());
    u0.evaluate(nullptr, 0, u.data());
    f.evaluate(u.data(), 0, fv.data());
    h.evaluate(u.data(), 0, hv.data());
    double mf = 0, mh = 0;
    for (std::size_t n = 0; n < u.size(); ++n) {
      mf = std::max(mf, std::abs(fv[n]));
      mh = std::max(mh, std::abs(hv[n]));
    }
    factor = std::max(mf * mh, 1e-300);
  }
  s.time.rate = stiffness_rate(s.grid, s.kernel, s.nu, factor, s.method, s.penalty);
  if (!std::isfinite(s.time.rate) || !(s.time.rate > 0)) throw std::invalid_argument("the stability rate is not finite");
  const IntegratorInfo& info = integrator_info(s.time.integrator);
  s.time.dt_limit = (info.stability > 0 ? info.stability : 2.0) / s.time.rate;
  if (s.time.dt_auto) s.time.dt = info.kind == IntegratorKind::explicit_rk ? s.time.safety * s.time.dt_limit : s.time.t_final;
  if (s.deck_identity.empty()) s.deck_identity = s.deck_resolved = "(built in code)";
}

bool DiffusionSpec::fused() const {
  return !direct && !nonlinear && has_fused_stepper(time.integrator, method, precision);
}

std::string backend_problem(const DiffusionSpec& s, int ranks) {
  const IntegratorInfo& info = integrator_info(s.time.integrator);
  if (std::find(info.backends.begin(), info.backends.end(), s.backend) == info.backends.end())
    return fmt::format("time.integrator {} runs on the {} backends", s.time.integrator,
                       info.backends.size() == 2 ? "cpu and mpi" : "cpu");
  if (s.backend == engine::Backend::cuda) {
    if (auto why = device_unsupported_reason(s.direct, s.nonlinear, s.time.integrator); !why.empty()) return why;
    if (s.precision == Precision::f32) return "precision: float runs on the CPU only (the device computes in double)";
  }
  if (s.time.lift != "none" && s.backend != engine::Backend::cpu)
    return fmt::format("time.lift: {} runs on the cpu backend only", s.time.lift);
  if (s.backend == engine::Backend::mpi) {
    if (s.geometry) return "a shape-defined Omega (domain.omega: {shape: ...}, boundary.surface/regions) runs serially: "
                           "use backend cpu";
    if (s.grid.dim < 2) return "the mpi backend distributes 2D and 3D decks only (this deck is 1D: use backend cpu)";
    if (s.direct) return "discretization.operator: direct is serial (use fft)";
    if (s.precision == Precision::f32) return "precision: float runs on the cpu backend only";
    const std::int64_t planes = s.grid.cells[std::size_t(s.grid.dim - 1)];
    if (ranks > planes)
      return fmt::format("{} ranks for {} planes along {} (slabs need ranks <= planes)", ranks, planes,
                         s.grid.dim == 3 ? "z" : "y");
  }
  return "";
}

DiffusionSpec read_spec(const DeckNode& root) {
  root.use_schema(diffusion_schema());  // the first unknown key is an error before anything is read
  DiffusionSpec s;
  s.nu = root.number("diffusivity");
  s.delta = root.number("horizon");
  s.threads = int(root.integer("threads"));
  s.precision = root.choice("precision") == "float" ? Precision::f32 : Precision::f64;
  read_grid(root, s);
  read_kernel(root, s);
  read_boundary(root, s);
  if (!s.geometry) check_domain_not_empty(root, s);  // shapes: the classification checks it
  read_time(root, s);
  read_outputs(root, s);
  read_backend(root, s);
  // Before anything proportional to the grid is computed or allocated: the memory estimate.
  s.memory = preflight_memory(root, s);
  finish_kernel_and_step(root, s);
  if (s.geometry) {  // classification and fictitious-node maps (their errors are input errors); then the exact estimate
    build_geometry(root, s);
    if (auto pr = root.optional_child("probes"))
      for (std::size_t i = 0; i < s.probes.size(); ++i) check_probe(pr->at(i), i, s.probes[i], s);
    s.memory = preflight_memory(root, s);
  }
  check_expressions(root, s);  // every expression evaluated on the grid it will use: NaN/inf is an input error
  check_domain(root, s);       // Omega holds nodes, the mirrors stay inside it
  identity(root, s);
  return s;
}

}  // namespace horizon::diffusion
