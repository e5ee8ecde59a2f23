// Deck -> CorrosionSpec: the schema-driven reader of `problem: corrosion`, its cross-key rules and input checks.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>

#include "horizon/core/deck.hpp"
#include "horizon/core/errors.hpp"
#include "horizon/core/expression.hpp"
#include "horizon/core/limits.hpp"
#include "horizon/core/parallel.hpp"
#include "horizon/core/schema.hpp"
#include "horizon/corrosion/spec.hpp"
#include "horizon/corrosion/stepper.hpp"
#include "horizon/diffusion/preflight.hpp"
#include "horizon/engine/fft.hpp"
#include "horizon/engine/node_function.hpp"
#include "horizon/engine/output_section.hpp"
#include "horizon/geometry/shape_reader.hpp"

namespace horizon::corrosion {
namespace {

const char* kAxes = "xyz";
constexpr double kMaxSteps = 1e12;
constexpr double kInf = std::numeric_limits<double>::infinity();

Point read_point(const DeckNode& n, const std::string& key, int dim) {
  std::vector<double> v = n.numbers(key);
  if (int(v.size()) != dim) n.fail_at(key, fmt::format("expected {} coordinates (one per axis), got {}", dim, v.size()));
  Point p{0, 0, 0};
  for (int a = 0; a < dim; ++a) p[std::size_t(a)] = v[std::size_t(a)];
  return p;
}

void read_box(const DeckNode& b, int dim, Point& lo, Point& hi) {
  lo = read_point(b, "lo", dim);
  hi = read_point(b, "hi", dim);
  for (int a = 0; a < dim; ++a)
    if (!(hi[std::size_t(a)] > lo[std::size_t(a)])) b.fail_at("hi", fmt::format("hi[{}] must exceed lo[{}]", a, a));
}

Primitive read_primitive(const DeckNode& p, int dim) {
  Primitive pr;
  const std::string shape = p.choice("shape");
  auto refuse_other = [&](const std::vector<std::string>& allowed) {
    for (const auto& k : p.keys())
      if (k != "shape" && std::find(allowed.begin(), allowed.end(), k) == allowed.end())
        p.fail_at(k, fmt::format("a {} takes {}", shape, fmt::join(allowed, ", ")));
  };
  if (shape == "box") {
    pr.type = Primitive::Type::box;
    refuse_other({"lo", "hi"});
    read_box(p, dim, pr.lo, pr.hi);
  } else if (shape == "sphere") {
    pr.type = Primitive::Type::sphere;
    refuse_other({"center", "radius"});
    pr.center = read_point(p, "center", dim);
    pr.radius = p.number("radius");
  } else {
    pr.type = Primitive::Type::polytope;
    refuse_other({"planes"});
    DeckNode pl = p.child("planes");
    if (!pl.is_sequence() || pl.size() == 0) pl.fail("expected a list of planes [a, b, c, d]");
    for (std::size_t i = 0; i < pl.size(); ++i) {
      DeckNode e = pl.at(i);
      if (!e.is_sequence() || int(e.size()) != dim + 1)
        e.fail(fmt::format("expected {} numbers (the normal's {} components, then d)", dim + 1, dim));
      std::array<double, 4> v{0, 0, 0, 0};
      double n2 = 0;
      for (int a = 0; a < dim; ++a) {
        v[std::size_t(a)] = e.at(std::size_t(a)).as_number();
        n2 += v[std::size_t(a)] * v[std::size_t(a)];
      }
      v[3] = e.at(std::size_t(dim)).as_number();
      if (!(n2 > 0)) e.fail("the plane's normal is zero");
      pr.planes.push_back(v);
    }
    pl.mark_all_known();
  }
  return pr;
}

// sample.shape: a geometry-layer shape (closed: a node on its surface, within tol, is solid); lo/hi are its bounds.
void read_sample_shape(const DeckNode& root, const DeckNode& sm, CorrosionSpec& s, int dim) {
  for (const char* k : {"box", "remove", "add"})
    if (sm.has(k)) sm.fail_at(k, "give either sample.shape or sample.box (with remove/add), not both");
  DeckNode node = sm.child("shape");
  const std::string base = std::filesystem::path(root.deck_file()).parent_path().string();
  std::shared_ptr<const geometry::Shape> shape = geometry::read_shape(node, dim, base, capped_threads(s.threads));
  const geometry::Aabb b = shape->bounds();
  for (int a = 0; a < dim; ++a) {
    if (!std::isfinite(b.lo[a]) || !std::isfinite(b.hi[a]))
      node.fail(fmt::format("the sample must be bounded (axis {} is not): intersect the shape with a box", kAxes[a]));
    s.sample.lo[std::size_t(a)] = b.lo[a];
    s.sample.hi[std::size_t(a)] = b.hi[a];
  }
  s.sample.shape = [shape](const Point& p, double tol) { return shape->contains({p[0], p[1], p[2]}, tol); };
}

void read_sample(const DeckNode& root, CorrosionSpec& s, int dim) {
  DeckNode sm = root.child("sample");
  if (sm.has("shape")) return read_sample_shape(root, sm, s, dim);
  if (!sm.has("box")) sm.fail("expected sample.box {lo, hi} (with optional remove/add) or sample.shape {shape: KIND, ...}");
  read_box(sm.child("box"), dim, s.sample.lo, s.sample.hi);
  for (const char* which : {"remove", "add"}) {
    auto list = sm.optional_child(which);
    if (!list) continue;
    if (!list->is_sequence()) list->fail("expected a list of primitives {shape: box|sphere|polytope, ...}");
    for (std::size_t i = 0; i < list->size(); ++i)
      (std::string(which) == "remove" ? s.sample.remove : s.sample.add).push_back(read_primitive(list->at(i), dim));
  }
}

void read_pits(const DeckNode& root, CorrosionSpec& s, int dim) {
  s.pit_concentration = 0.9 * s.mat.C_sat;
  auto pits = root.optional_child("pits");
  if (!pits) return;
  if (pits->has("concentration")) s.pit_concentration = pits->number("concentration");
  else pits->set_resolved("concentration", YAML::Node(s.pit_concentration));
  if (!(s.pit_concentration < s.mat.C_sat))
    pits->fail_at("concentration", fmt::format("the pits hold liquid: expected a concentration below C_sat = {}",
                                               s.mat.C_sat));
  if (auto list = pits->optional_child("list")) {
    if (!list->is_sequence()) list->fail("expected a list of {center, radius}");
    for (std::size_t i = 0; i < list->size(); ++i) {
      DeckNode p = list->at(i);
      s.pits.push_back({read_point(p, "center", dim), p.number("radius")});
    }
  }
  if (auto rnd = pits->optional_child("random")) {
    const Point lo = read_point(*rnd, "lo", dim), hi = read_point(*rnd, "hi", dim);
    for (int a = 0; a < dim; ++a)
      if (hi[std::size_t(a)] < lo[std::size_t(a)]) rnd->fail_at("hi", fmt::format("hi[{}] is below lo[{}]", a, a));
    std::vector<double> r = rnd->numbers("radius");
    if (r.size() != 2 || !(r[0] > 0) || r[1] < r[0]) rnd->fail_at("radius", "expected [r_min, r_max] with 0 < r_min <= r_max");
    const long long seed = rnd->integer("seed");
    auto drawn = random_pits(int(rnd->integer("count")), std::uint64_t(seed), lo, hi, r[0], r[1], dim);
    s.pits.insert(s.pits.end(), drawn.begin(), drawn.end());
  }
}

void read_grid(const DeckNode& root, CorrosionSpec& s) {
  DeckNode disc = root.child("discretization");
  std::vector<long long> cells = disc.integers("cells");
  if (cells.empty() || cells.size() > 3) disc.fail_at("cells", "expected 1 to 3 entries, one per axis");
  const int dim = int(cells.size());
  for (std::size_t a = 0; a < cells.size(); ++a)
    if (cells[a] < 2) disc.fail_at("cells", fmt::format("cells[{}] = {}: at least 2 nodes per axis", a, cells[a]));
  Grid lim;
  lim.dim = dim;
  for (int a = 0; a < dim; ++a) lim.cells[std::size_t(a)] = cells[std::size_t(a)];
  if (auto why = diffusion::grid_limit_problem(lim); !why.empty())
    disc.fail_at("cells", fmt::format("cells [{}]: {}", fmt::join(cells, ", "), why));
  s.planner = engine::parse_planner(disc.choice("planner"));
  read_sample(root, s, dim);

  DeckNode dom = root.section("domain");
  Point olo{}, ohi{}, blo{}, bhi{};
  if (auto om = dom.optional_child("omega")) {
    read_box(*om, dim, olo, ohi);
  } else {
    for (int a = 0; a < dim; ++a) {
      olo[std::size_t(a)] = s.sample.lo[std::size_t(a)] - s.delta;
      ohi[std::size_t(a)] = s.sample.hi[std::size_t(a)] + s.delta;
    }
    DeckNode o = dom.section("omega");
    o.set_resolved("lo", YAML::Node(std::vector<double>(olo.begin(), olo.begin() + dim)));
    o.set_resolved("hi", YAML::Node(std::vector<double>(ohi.begin(), ohi.begin() + dim)));
  }
  if (auto bx = dom.optional_child("box")) {
    read_box(*bx, dim, blo, bhi);
  } else {
    for (int a = 0; a < dim; ++a) {
      blo[std::size_t(a)] = olo[std::size_t(a)] - s.delta;
      bhi[std::size_t(a)] = ohi[std::size_t(a)] + s.delta;
    }
    DeckNode b = dom.section("box");
    b.set_resolved("lo", YAML::Node(std::vector<double>(blo.begin(), blo.begin() + dim)));
    b.set_resolved("hi", YAML::Node(std::vector<double>(bhi.begin(), bhi.begin() + dim)));
  }
  s.domain.omega_lo = olo;
  s.domain.omega_hi = ohi;
  Grid& g = s.grid;
  g.dim = dim;
  for (int a = 0; a < dim; ++a) {
    const std::size_t A = std::size_t(a);
    g.cells[A] = cells[A];
    g.lo[A] = blo[A];
    g.spacing[A] = (bhi[A] - blo[A]) / double(cells[A]);
    const double tol = 1e-9 * g.spacing[A];
    if (s.delta < g.spacing[A] * (1 - 1e-12))
      root.fail_at("horizon", fmt::format("horizon {} is not resolved on axis {}: smaller than the spacing {} "
                                          "(increase discretization.cells)", s.delta, kAxes[a], g.spacing[A]));
    if (2 * s.delta >= bhi[A] - blo[A])
      root.fail_at("horizon", fmt::format("horizon {} is wider than the periodic box allows on axis {}", s.delta, kAxes[a]));
    if (olo[A] - s.delta < blo[A] - tol || ohi[A] + s.delta > bhi[A] + tol)
      dom.fail_at("box", fmt::format("Omega grown by the horizon, [{}, {}] on axis {}, must lie in the box [{}, {}]",
                                     olo[A] - s.delta, ohi[A] + s.delta, kAxes[a], blo[A], bhi[A]));
    if (s.sample.lo[A] < olo[A] - tol || s.sample.hi[A] > ohi[A] + tol)
      root.child("sample").fail_at("box", fmt::format("the sample box must lie inside Omega (axis {}: sample [{}, {}], "
                                                      "Omega [{}, {}])", kAxes[a], s.sample.lo[A], s.sample.hi[A],
                                                      olo[A], ohi[A]));
    if (ohi[A] - olo[A] < s.delta)
      dom.fail_at("omega", fmt::format("Omega is thinner than the horizon on axis {}: the fictitious-node mirrors would "
                                       "leave it", kAxes[a]));
  }
}

void read_boundary(const DeckNode& root, CorrosionSpec& s) {
  const int dim = s.grid.dim;
  DeckNode bnd = root.section("boundary");
  s.boundary.mirror = bnd.choice("mirror") == "nearest" ? engine::Mirror::nearest : engine::Mirror::interpolate;
  std::vector<std::string> faces;
  for (int a = 0; a < dim; ++a) {
    faces.push_back(fmt::format("{}-", kAxes[a]));
    faces.push_back(fmt::format("{}+", kAxes[a]));
  }
  for (const auto& key : bnd.keys())
    if (key != "mirror" && std::find(faces.begin(), faces.end(), key) == faces.end())
      bnd.fail_at(key, fmt::format("no face '{}' in a {}D deck (faces: {})", key, dim, fmt::join(faces, ", ")));
  for (const auto& key : faces) {
    engine::Face f;
    f.name = key;
    f.axis = int(std::string(kAxes).find(key[0]));
    const bool lo = key[1] == '-';
    f.position = lo ? s.domain.omega_lo[std::size_t(f.axis)] : s.domain.omega_hi[std::size_t(f.axis)];
    f.sign = lo ? -1 : +1;
    if (bnd.has(key)) {
      DeckNode e = bnd.child(key);
      if (!e.is_map()) e.fail("expected {type: dirichlet|neumann, value: ...}");
      f.type = e.choice("type") == "dirichlet" ? engine::BcType::dirichlet : engine::BcType::neumann;
      f.value = read_expression(e, "value", engine::node_variables(), e.scalar_text("value"));
    } else {  // the authors' condition: C = 0 on every face (the bulk liquid far away)
      f.type = engine::BcType::dirichlet;
      f.value = Expression("0", engine::node_variables());
    }
    s.boundary.outer.push_back(std::move(f));
  }
}

void read_material(const DeckNode& root, CorrosionSpec& s) {
  DeckNode c = root.child("corrosion");
  const std::string m = c.choice("model");
  s.model = m == "activation" ? Model::activation : m == "diffusion" ? Model::diffusion : Model::pitting;
  s.mat.K = c.number("K");
  s.mat.i = c.number("i");
  s.mat.n = c.number("n");
  s.mat.C_sat = c.number("C_sat");
  s.mat.C_solid = c.number("C_solid");
  if (!(s.mat.C_solid > s.mat.C_sat))
    c.fail_at("C_solid", fmt::format("C_solid = {} must exceed C_sat = {} (a solid node turns liquid below C_sat)",
                                     s.mat.C_solid, s.mat.C_sat));
  s.normalize = c.choice("normalize") == "continuum" ? Normalize::continuum : Normalize::discrete;
  s.liquid_initial = c.number("liquid_initial");
  if (!(s.liquid_initial < s.mat.C_sat))
    c.fail_at("liquid_initial", fmt::format("the liquid must start below C_sat = {}", s.mat.C_sat));
  const bool salt = c.boolean("salt_layer");
  if (salt && s.model == Model::activation)
    c.fail_at("salt_layer", "model: activation keeps the liquid at 0: a salt layer never forms (use diffusion or pitting)");
  if (!salt && c.has("salt_model")) c.fail_at("salt_model", "corrosion.salt_model applies with salt_layer: true");
  s.salt = !salt ? Salt::none : c.choice("salt_model") == "capped" ? Salt::capped : Salt::binary;
}

std::int64_t step_count(const DeckNode& tm, double t_final, double dt) {
  const double n = std::ceil(t_final / dt - 1e-9);
  if (!(n <= kMaxSteps))
    tm.fail_at("dt", fmt::format("t_final / dt = {:.3g} steps: more than the {:.0e} a run may take", n, kMaxSteps));
  return std::max<std::int64_t>(1, std::int64_t(n));
}

void read_time(const DeckNode& root, CorrosionSpec& s) {
  DeckNode tm = root.child("time");
  TimeSpec& t = s.time;
  t.integrator = tm.choice("integrator");
  const IntegratorInfo* info = nullptr;
  for (const auto& r : integrator_table())
    if (r.name == t.integrator) info = &r;
  if (info->diffusion_models_only && !s.diffuses())
    tm.fail_at("integrator", fmt::format("time.integrator {} accelerates the diffusion part; model: activation has none "
                                         "(its rates are constant between mask changes): use euler", t.integrator));
  t.t_final = tm.number("t_final");
  t.safety = tm.number("safety");
  t.force_dt = tm.boolean("force_dt");
  // Adaptive steps: with time.rtol/atol the step follows RKL2's error estimate and the mask bound; with
  // time.mask_tolerance alone it follows the mask bound only (the error estimate cannot see past the fast relaxation
  // of every node that turns liquid: docs/corrosion.md).
  t.error_control = tm.has("rtol") || tm.has("atol");
  t.adaptive = t.error_control || tm.has("mask_tolerance");
  if (t.adaptive) {
    if (!info->adaptive)
      tm.fail_at(tm.has("rtol") ? "rtol" : tm.has("atol") ? "atol" : "mask_tolerance",
                 "adaptive steps (time.rtol/atol, time.mask_tolerance) need time.integrator: rkl2");
    t.mask_tolerance = tm.number("mask_tolerance");
    t.dt_initial = tm.number("dt_initial");
  } else if (tm.has("dt_initial")) {
    tm.fail_at("dt_initial", "time.dt_initial applies to adaptive steps (time.rtol/atol or time.mask_tolerance with rkl2)");
  }
  if (t.error_control) {
    t.rtol = tm.has("rtol") ? tm.number("rtol") : 1e-3;
    t.atol = tm.has("atol") ? tm.number("atol") : t.rtol * s.mat.C_sat;
    tm.set_resolved("rtol", YAML::Node(t.rtol));
    tm.set_resolved("atol", YAML::Node(t.atol));
    if (t.rtol + t.atol <= 0) tm.fail_at("rtol", "expected rtol >= 0, atol >= 0, not both 0");
  }
  if (tm.has("stages")) {
    if (t.integrator != "rkl2" || t.adaptive) tm.fail_at("stages", "time.stages applies to fixed-step rkl2");
    t.stages = int(tm.integer("stages"));
  }
}

// The kernel constants, the grid sums, the rate and the step (work proportional to the grid: after the preflight).
void finish_time(const DeckNode& root, CorrosionSpec& s) {
  DeckNode tm = root.child("time");
  TimeSpec& t = s.time;
  const std::string dt_text = tm.scalar_text("dt");
  t.dt_auto = dt_text == "auto";
  if (t.dt_auto && t.integrator == "rkl2" && !t.adaptive)
    tm.fail_at("dt", "fixed-step rkl2 needs a step time.dt (or give time.rtol for adaptive steps)");
  if (!t.dt_auto) {
    char* end = nullptr;
    t.dt = std::strtod(dt_text.c_str(), &end);
    if (end == dt_text.c_str() || *end != '\0' || !std::isfinite(t.dt) || !(t.dt > 0))
      tm.fail_at("dt", fmt::format("expected a number > 0 or auto, got '{}'", dt_text));
  }
  complete(s);
  if (t.dt_auto) tm.set_resolved("dt", YAML::Node(t.dt));
  if (t.integrator == "euler" && s.diffuses() && t.dt > t.dt_limit) {
    if (!t.force_dt)
      tm.fail_at("dt", fmt::format("dt = {} s is above forward Euler's stability limit {:.6g} s on the diffusion part "
                                   "(2 / (beta_d - min mu_d_hat); the authors' 1/beta_d = {:.6g} s); use a smaller dt, "
                                   "dt: auto, time.integrator: rkl2, or time.force_dt: true",
                                   t.dt, t.dt_limit, 1.0 / s.beta_d));
    s.warnings.push_back(fmt::format("time.dt = {:.6g} s is {:.3g} x forward Euler's stability limit {:.6g} s "
                                     "(time.force_dt)", t.dt, t.dt / t.dt_limit, t.dt_limit));
  }
  const double jump = s.mat.C_solid - s.mat.C_sat;
  if (!t.adaptive && t.dt * s.beta_c >= jump) {
    if (!t.force_dt)
      tm.fail_at("dt", fmt::format("dt = {} s lets a solid node lose dt beta_c = {:.6g} mol/m^3 in one step, more than "
                                   "C_solid - C_sat = {:.6g}: the front could skip nodes (dt < {:.6g} s, or "
                                   "time.force_dt: true)", t.dt, t.dt * s.beta_c, jump, jump / s.beta_c));
    s.warnings.push_back(fmt::format("time.dt = {:.6g} s: dt beta_c exceeds C_solid - C_sat (time.force_dt)", t.dt));
  }
  if (t.integrator == "rkl2" && !t.adaptive) {
    const double st = (-1.0 + std::sqrt(9.0 + 8.0 * t.rate * t.dt / t.safety)) / 2.0;
    if (!(st <= 100000.0)) tm.fail_at("dt", fmt::format("rkl2 at dt = {:.3g} s would need {:.3g} stages", t.dt, st));
    if (t.stages > 0 && t.stages < rkl2_stage_count(t.rate, t.dt, t.safety))
      tm.fail_at("stages", fmt::format("time.stages = {} is below the {} stages RKL2 needs at dt = {} s", t.stages,
                                       rkl2_stage_count(t.rate, t.dt, t.safety), t.dt));
  }
  step_count(tm, t.t_final, t.adaptive ? t.t_final : t.dt);
}

void read_outputs(const DeckNode& root, CorrosionSpec& s) {
  const int dim = s.grid.dim;
  if (auto pr = root.optional_child("probes")) {
    if (!pr->is_sequence()) pr->fail("expected a list of points");
    for (std::size_t i = 0; i < pr->size(); ++i) {
      DeckNode p = pr->at(i);
      if (!p.is_sequence() || int(p.size()) != dim) p.fail(fmt::format("expected a point with {} coordinates", dim));
      std::array<double, 3> x{0, 0, 0};
      for (int a = 0; a < dim; ++a) {
        x[std::size_t(a)] = p.at(std::size_t(a)).as_number();
        if (x[std::size_t(a)] < s.domain.omega_lo[std::size_t(a)] || x[std::size_t(a)] > s.domain.omega_hi[std::size_t(a)])
          p.fail(fmt::format("probe outside the Omega box on axis {}", kAxes[a]));
      }
      s.probes.push_back(x);
    }
    pr->mark_all_known();
  }
  DeckNode out = root.section("output");
  engine::read_output_section(out, s.output, s.time.t_final);
  s.output.pits = out.boolean("pits");
  s.output.slices = out.boolean("slices");
}

void read_backend(const DeckNode& root, CorrosionSpec& s) {
  s.backend_name = root.choice("backend");
  std::string why;
  s.backend = engine::resolve_backend(s.backend_name, parallel::size(), why);
  if (s.backend_name == "cuda")
    why = "problem: corrosion runs on the cpu and mpi backends (the CUDA field engine implements diffusion only): use "
          "backend cpu or mpi";
  if (why.empty() && s.backend == engine::Backend::mpi) {
    if (s.grid.dim < 2) why = "the mpi backend distributes 2D and 3D decks only (this deck is 1D: use backend cpu)";
    const std::int64_t planes = s.grid.cells[std::size_t(s.grid.dim - 1)];
    if (why.empty() && parallel::size() > planes)
      why = fmt::format("{} ranks for {} planes (slabs need ranks <= planes)", parallel::size(), planes);
  }
  if (!why.empty())
    root.fail_at("backend", fmt::format("backend {} ({}): {}", s.backend_name, engine::backend_name(s.backend), why));
}

preflight::MemoryEstimate preflight_memory(const DeckNode& root, const CorrosionSpec& s) {
  const Grid& g = s.grid;
  const double np = double(g.padded_size()), n = double(g.nodes());
  const int buffers = s.time.integrator == "rkl2" ? 10 : s.diffuses() ? 4 : 1;
  preflight::MemoryEstimate e;
  e.phase = "time loop";
  e.add("C", 8 * np);
  e.add(fmt::format("{} work arrays ({})", buffers, s.time.integrator), 8.0 * buffers * np);
  e.add("multipliers (mu_d, mu_c)", 2 * 8.0 * double(g.spectral_size()));
  e.add("masks and node kinds", 2 * np);
  e.add("corrosion times", 8 * np);
  e.add("output gathers (rank 0)", 3 * 8 * n);
  e.finish();
  preflight::check_memory(root.child("discretization"), "cells",
                          fmt::format("cells [{}] ({})",
                                      fmt::join(std::vector<std::int64_t>(g.cells.begin(), g.cells.begin() + g.dim), ", "),
                                      s.time.integrator),
                          e, "reduce discretization.cells");
  return e;
}

void identity(const DeckNode& root, CorrosionSpec& s) {
  YAML::Node id = YAML::Clone(root.yaml());
  id.remove("output");
  id.remove("backend");
  id.remove("threads");
  s.deck_resolved = YAML::Dump(id);
  if (id["time"].IsMap()) id["time"].remove("t_final");
  s.deck_identity = YAML::Dump(id);
}

}  // namespace

double diffusion_rate(const Grid& g, const Kernels& k) {
  engine::AlignedBuffer buf(g.padded_size());
  engine::FftPair fft(g, buf.data(), 1, engine::Planner::estimate);
  sample_radial(g, g, [&](double r) { return k.diffusion(r); }, buf.data());
  fft.forward();
  const fftw_complex* c = fft.spectrum();
  double mn = kInf;
  for (std::int64_t q = 0; q < g.spectral_size(); ++q) mn = std::min(mn, c[q][0]);
  const double beta = grid_sum(g, [&](double r) { return k.diffusion(r); });
  return beta - mn * g.cell_volume();
}

void complete(CorrosionSpec& s) {
  const Grid& g = s.grid;
  const double q = s.mat.q();
  if (s.normalize == Normalize::continuum) {
    s.kernels = {s.delta, continuum_diffusion_constant(g.dim, s.mat.K, s.delta),
                 continuum_dissolution_constant(g.dim, q, s.delta)};
  } else {
    const UnitMoments m = unit_moments(g, s.delta);
    s.kernels = {s.delta, 2.0 * s.mat.K / m.second, q / m.half_first};
  }
  const Kernels k = s.kernels;
  s.beta_d = grid_sum(g, [&](double r) { return k.diffusion(r); });
  s.beta_c = grid_sum(g, [&](double r) { return k.dissolution(r); });
  TimeSpec& t = s.time;
  if (s.diffuses()) {
    if (!(t.rate > 0)) t.rate = diffusion_rate(g, k);
    t.dt_limit = 2.0 / t.rate;
  } else {
    t.rate = 0;
    t.dt_limit = kInf;
  }
  if (t.dt_auto) {
    if (t.adaptive) t.dt = t.t_final;
    else if (s.diffuses()) t.dt = t.safety * t.dt_limit;
    else t.dt = s.mat.C_sat / s.beta_c;  // the authors' activation-controlled rule (kernel_functions.m)
    t.dt = std::min(t.dt, t.t_final);
  }
  if (s.deck_identity.empty()) s.deck_identity = s.deck_resolved = "(built in code)";
}

CorrosionSpec read_spec(const DeckNode& root) {
  root.use_schema(corrosion_schema());
  CorrosionSpec s;
  s.delta = root.number("horizon");
  s.threads = int(root.integer("threads"));
  read_material(root, s);
  read_grid(root, s);
  read_pits(root, s, s.grid.dim);
  if (s.model == Model::pitting && s.pits.empty())
    root.fail_at("pits", "model: pitting dissolves the sample only into the liquid inside it: give initial pits (pits.list "
                         "or pits.random)");
  read_boundary(root, s);
  read_time(root, s);
  read_outputs(root, s);
  read_backend(root, s);
  s.memory = preflight_memory(root, s);
  finish_time(root, s);
  identity(root, s);
  return s;
}

}  // namespace horizon::corrosion
