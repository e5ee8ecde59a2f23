// Deck -> MechanicsSpec: the schema-driven reader of `problem: mechanics`, its cross-key rules and derived constants.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "horizon/core/deck.hpp"
#include "horizon/core/errors.hpp"
#include "horizon/core/parallel.hpp"
#include "horizon/core/preflight.hpp"
#include "horizon/core/schema.hpp"
#include "horizon/engine/decomposition.hpp"
#include "horizon/engine/fft_size.hpp"
#include "horizon/engine/node_function.hpp"
#include "horizon/engine/output_section.hpp"
#include "horizon/mechanics/operator.hpp"
#include "horizon/mechanics/spec.hpp"

namespace horizon::mechanics {
namespace {

const char* kAxes = "xyz";

std::array<double, 3> read_point(const DeckNode& n, const std::string& key, int dim) {
  std::vector<double> v = n.numbers(key);
  if (int(v.size()) != dim) n.fail_at(key, fmt::format("expected {} coordinates (one per axis), got {}", dim, v.size()));
  std::array<double, 3> p{0, 0, 0};
  for (int a = 0; a < dim; ++a) p[std::size_t(a)] = v[std::size_t(a)];
  return p;
}

// A vector of `dim` expressions [e_x, e_y, e_z] at `key` (absent: zeros, or empty when `optional_empty`).
std::vector<Expression> read_vector(const DeckNode& node, const std::string& key, int dim, bool empty_when_absent = false) {
  std::vector<Expression> v;
  if (!node.has(key)) {
    if (empty_when_absent) return v;
    for (int a = 0; a < dim; ++a) v.emplace_back("0", mechanics_variables());
    return v;
  }
  DeckNode e = node.child(key);
  e.mark_all_known();
  if (!e.is_sequence() || int(e.size()) != dim)
    e.fail(fmt::format("expected a list of {} expressions [{}] (one per axis)", dim,
                       dim == 1 ? "e_x" : dim == 2 ? "e_x, e_y" : "e_x, e_y, e_z"));
  for (int a = 0; a < dim; ++a) {
    DeckNode c = e.at(std::size_t(a));
    if (!c.is_scalar()) c.fail("expected a number or an expression");
    try {
      v.emplace_back(c.as_scalar_text(), mechanics_variables());
    } catch (const std::invalid_argument& err) {
      c.fail(fmt::format("expression does not parse: {}", err.what()));
    }
  }
  return v;
}

void read_material(const DeckNode& root, MechanicsSpec& s) {
  DeckNode m = root.child("material");
  MaterialSpec& mt = s.material;
  mt.model = m.choice("model") == "state_based" ? MaterialModel::state_based : MaterialModel::bond_based;
  mt.E = m.number("E");
  mt.rho = m.number("rho");
  if (m.has("G0")) mt.G0 = m.number("G0");
  const int dim = s.dim();
  if (dim != 2 && m.has("plane")) m.fail_at("plane", "material.plane applies to 2D decks only");
  mt.plane_strain = dim == 2 && m.choice("plane") == "strain";
  mt.discrete_normalize = m.choice("normalize") == "discrete";
  mt.trapezoid = m.choice("quadrature") == "trapezoid";
  const double fixed = dim == 2 && !mt.plane_strain ? 1.0 / 3.0 : 0.25;
  if (mt.model == MaterialModel::bond_based) {
    if (m.has("nu") && std::abs(m.number("nu") - fixed) > 1e-12)
      m.fail_at("nu", fmt::format("a bond-based solid has nu = {} here ({}): give material.model: state_based for "
                                  "another Poisson ratio", dim == 2 && !mt.plane_strain ? "1/3" : "1/4",
                                  dim == 3 ? "3D" : dim == 2 ? (mt.plane_strain ? "2D plane strain" : "2D plane stress") : "1D"));
    mt.nu = fixed;
  } else {
    if (dim == 1) m.fail_at("model", "the state-based model needs a 2D or 3D deck (in 1D it is the bond-based bar)");
    if (!m.has("nu")) m.fail_at("nu", "required key is missing for material.model: state_based: expected a number in (-1, 0.5)");
    mt.nu = m.number("nu");
    if (dim == 2 && !mt.plane_strain && mt.nu >= 0.5)
      m.fail_at("nu", "plane stress needs nu < 1/2");
  }
}

void read_grid(const DeckNode& root, MechanicsSpec& s, int dim) {
  DeckNode disc = root.child("discretization");
  std::vector<long long> cells = disc.integers("cells");
  (void)dim;
  s.planner = engine::parse_planner(disc.choice("planner"));
  DeckNode dom = root.child("domain");
  DeckNode om = dom.child("omega");
  const int d = int(cells.size());
  s.domain.omega_lo = read_point(om, "lo", d);
  s.domain.omega_hi = read_point(om, "hi", d);
  for (int a = 0; a < d; ++a)
    if (!(s.domain.omega_hi[std::size_t(a)] > s.domain.omega_lo[std::size_t(a)]))
      om.fail_at("hi", fmt::format("hi[{}] must exceed lo[{}]", a, a));
  std::array<double, 3> blo{}, bhi{};
  s.periodic = dom.boolean("periodic");
  if (s.periodic) {
    if (dom.has("box")) dom.fail_at("box", "a periodic domain is its own box: give domain.omega only");
    blo = s.domain.omega_lo;
    bhi = s.domain.omega_hi;
    for (int a = 0; a < d; ++a)  // every node of the cell is in Omega
      s.domain.omega_hi[std::size_t(a)] = blo[std::size_t(a)] + (bhi[std::size_t(a)] - blo[std::size_t(a)]) *
                                                                   double(cells[std::size_t(a)] - 1) / double(cells[std::size_t(a)]);
  } else if (auto b = dom.optional_child("box")) {
    blo = read_point(*b, "lo", d);
    bhi = read_point(*b, "hi", d);
  } else {
    // Omega grown by delta on either side plus one spacing h = (L + 2 delta)/(cells - 1): the periodic box then holds
    // the two fictitious layers on distinct nodes (with exactly L + 2 delta the node at Omega_hi + delta would be the
    // node at Omega_lo - delta).
    for (int a = 0; a < d; ++a) {
      const double L2 = s.domain.omega_hi[std::size_t(a)] - s.domain.omega_lo[std::size_t(a)] + 2 * s.layer();
      blo[std::size_t(a)] = s.domain.omega_lo[std::size_t(a)] - s.layer();
      bhi[std::size_t(a)] = s.domain.omega_hi[std::size_t(a)] + s.layer() + L2 / double(cells[std::size_t(a)] - 1);
    }
    DeckNode bx = dom.section("box");
    bx.set_resolved("lo", YAML::Node(std::vector<double>(blo.begin(), blo.begin() + d)));
    bx.set_resolved("hi", YAML::Node(std::vector<double>(bhi.begin(), bhi.begin() + d)));
  }
  Grid& g = s.grid;
  g.dim = d;
  for (int a = 0; a < d; ++a) {
    const double L = bhi[std::size_t(a)] - blo[std::size_t(a)];
    if (!(L > 0)) dom.fail_at("box", fmt::format("box hi[{}] must exceed lo[{}]", a, a));
    g.cells[std::size_t(a)] = cells[std::size_t(a)];
    g.lo[std::size_t(a)] = blo[std::size_t(a)];
    g.spacing[std::size_t(a)] = L / double(cells[std::size_t(a)]);
    if (s.delta < g.spacing[std::size_t(a)] * (1 - 1e-12))
      root.fail_at("horizon", fmt::format("horizon {} is not resolved on axis {}: smaller than the spacing {} "
                                          "(increase discretization.cells)", s.delta, kAxes[a], g.spacing[std::size_t(a)]));
    const double tol = 1e-9 * g.spacing[std::size_t(a)];
    if (s.domain.omega_lo[std::size_t(a)] < blo[std::size_t(a)] - tol || s.domain.omega_hi[std::size_t(a)] > bhi[std::size_t(a)] + tol)
      dom.fail_at("omega", fmt::format("the Omega box leaves the periodic box on axis {}", kAxes[a]));
  }
  // fft_size: friendly grows the box on its hi side, at the same spacing and node positions, to 7-smooth node counts:
  // the added nodes lie outside Omega (more than delta from it), so they carry no displacement and the result equals
  // the exact box's to round-off of the transforms (tests/cli/mechanics_contract.sh).
  if (disc.choice("fft_size") == "friendly") {
    if (s.periodic) disc.fail_at("fft_size", "a periodic domain is its own box and cannot grow: use fft_size: exact");
    for (int a = 0; a < d; ++a) g.cells[std::size_t(a)] = engine::fft_friendly_size(g.cells[std::size_t(a)]);
  }
}

void read_geometry(const DeckNode& root, MechanicsSpec& s) {
  const int dim = s.dim();
  DeckNode dom = root.child("domain");
  if (auto cuts = dom.optional_child("cutouts")) {
    if (!cuts->is_sequence()) cuts->fail("expected a list of shapes");
    for (std::size_t i = 0; i < cuts->size(); ++i) {
      DeckNode c = cuts->at(i);
      engine::Shape sh;
      const std::string shape = c.choice("shape");
      if (shape == "box") {
        sh.type = engine::Shape::Type::box;
        sh.lo = read_point(c, "lo", dim);
        sh.hi = read_point(c, "hi", dim);
        for (int a = 0; a < dim; ++a)
          if (!(sh.hi[std::size_t(a)] > sh.lo[std::size_t(a)])) c.fail_at("hi", fmt::format("hi[{}] must exceed lo[{}]", a, a));
      } else if (shape == "sphere") {
        sh.type = engine::Shape::Type::sphere;
        sh.center = read_point(c, "center", dim);
        sh.radius = c.number("radius");
      } else {
        if (dim != 3) c.fail_at("shape", "a cylinder needs a 3D deck");
        sh.type = engine::Shape::Type::cylinder;
        sh.center = read_point(c, "center", dim);
        sh.radius = c.number("radius");
        sh.half_length = c.number("half_length");
        const std::string ax = c.choice("axis");
        sh.axis = ax == "x" ? 0 : ax == "y" ? 1 : 2;
      }
      s.domain.cutouts.push_back(sh);
      std::vector<Expression> vol;
      if (auto b = c.optional_child("boundary")) {
        if (!b->has("volume")) b->fail("a mechanics cutout takes boundary: {volume: [g_x, ...]} (or nothing: a free surface)");
        vol = read_vector(*b, "volume", dim);
      }
      s.cutout_free.push_back(vol.empty());
      s.cutout_volume.push_back(std::move(vol));
    }
  }
  if (auto pc = dom.optional_child("precracks")) {
    if (!pc->is_sequence()) pc->fail("expected a list of boxes {lo, hi}");
    for (std::size_t i = 0; i < pc->size(); ++i) {
      DeckNode c = pc->at(i);
      engine::Shape sh;
      sh.type = engine::Shape::Type::box;
      sh.lo = read_point(c, "lo", dim);
      sh.hi = read_point(c, "hi", dim);
      for (int a = 0; a < dim; ++a)
        if (!(sh.hi[std::size_t(a)] > sh.lo[std::size_t(a)])) c.fail_at("hi", fmt::format("hi[{}] must exceed lo[{}]", a, a));
      s.precracks.push_back(sh);
    }
  }
}

void read_boundary(const DeckNode& root, MechanicsSpec& s) {
  const int dim = s.dim();
  std::vector<std::string> names;
  for (int a = 0; a < dim; ++a) {
    for (int sg : {-1, 1}) {
      FaceSpec f;
      f.name = fmt::format("{}{}", kAxes[a], sg < 0 ? '-' : '+');
      f.axis = a;
      f.sign = sg;
      f.position = sg < 0 ? s.domain.omega_lo[std::size_t(a)] : s.domain.omega_hi[std::size_t(a)];
      for (int c = 0; c < dim; ++c) f.value.emplace_back("0", mechanics_variables());
      s.faces.push_back(std::move(f));
      names.push_back(s.faces.back().name);
    }
  }
  auto bnd = root.optional_child("boundary");
  if (!bnd) return;
  if (!bnd->is_map()) bnd->fail("expected a map: volume: [..], or face conditions x-, x+, ...");
  if (bnd->has("volume")) {
    s.volume = read_vector(*bnd, "volume", dim);
    for (const auto& k : bnd->keys())
      if (k != "volume") bnd->fail_at(k, "give either boundary.volume (u = g on all of Gamma) or face conditions, not both");
    return;
  }
  for (const auto& k : bnd->keys()) {
    auto it = std::find(names.begin(), names.end(), k);
    if (it == names.end())
      bnd->fail_at(k, fmt::format("a {}D deck has the faces {}", dim, fmt::join(names, ", ")));
    FaceSpec& f = s.faces[std::size_t(it - names.begin())];
    DeckNode e = bnd->child(k);
    if (!e.is_map()) e.fail("expected {type: free|displacement|traction, value: [..]}");
    const std::string type = e.choice("type");
    f.type = type == "free" ? FaceType::free : type == "displacement" ? FaceType::displacement : FaceType::traction;
    if (f.type != FaceType::traction && e.has("treatment"))
      e.fail_at("treatment", "treatment applies to traction faces only");
    if (f.type == FaceType::traction)
      f.treatment = e.choice("treatment") == "body_force" ? TractionTreatment::body_force : TractionTreatment::fictitious;
    if (f.type == FaceType::free) {
      if (e.has("value")) e.fail_at("value", "a free face takes no value");
    } else {
      if (!e.has("value")) e.fail_at("value", fmt::format("required key is missing: expected a list of {} expressions", dim));
      f.value = read_vector(e, "value", dim);
    }
  }
}

// The periodic box must hold the Gamma layer of every fictitious face (Omega +- delta); a free face needs only the gap
// between Omega and its periodic image (box length >= Omega length + delta) so that no bond wraps around.
void check_box(const DeckNode& root, const MechanicsSpec& s) {
  const Grid& g = s.grid;
  if (s.periodic) {
    if (!s.volume.empty()) root.fail_at("boundary", "a periodic domain has no boundary");
    for (const FaceSpec& f : s.faces)
      if (f.type != FaceType::free) root.fail_at("boundary", "a periodic domain has no boundary faces");
    for (int a = 0; a < s.dim(); ++a)
      if (2 * s.delta >= double(g.cells[std::size_t(a)]) * g.spacing[std::size_t(a)])
        root.fail_at("horizon", "horizon wider than half the periodic cell");
    return;
  }
  DeckNode dom = root.child("domain");
  for (int a = 0; a < s.dim(); ++a) {
    const double h = g.spacing[std::size_t(a)], tol = 1e-9 * h;
    const double lo = g.lo[std::size_t(a)], hi = lo + double(g.cells[std::size_t(a)]) * h;
    const double olo = s.domain.omega_lo[std::size_t(a)], ohi = s.domain.omega_hi[std::size_t(a)];
    bool fict = !s.volume.empty();
    for (const FaceSpec& f : s.faces)
      if (f.axis == a && (f.type == FaceType::displacement || (f.type == FaceType::traction && f.treatment == TractionTreatment::fictitious)))
        fict = true;
    // The layer [Omega_lo - delta, Omega_hi + delta] on distinct nodes of the periodic box: box length >= L + 2 delta + h.
    const double w = s.layer();
    if (fict && (olo - w < lo - tol || ohi + w + h > hi + tol))
      root.fail_at("horizon", fmt::format("horizon {} is wider than the box allows on axis {}: the fictitious layers "
                                          "[{}, {}] and [{}, {}] (thickness {}) must lie in the periodic box [{}, {}) on "
                                          "distinct nodes (box length >= Omega length + 2 x layer + spacing; the default "
                                          "box is that)", s.delta, kAxes[a], olo - w, olo, ohi, ohi + w,
                                          s.state_based() ? "2 delta, state-based" : "delta", lo, hi));
    if (!fict && (hi - lo) - (ohi - olo) < s.delta * (1 - 1e-12))
      root.fail_at("horizon", fmt::format("horizon {} is wider than the gap between Omega and its periodic image on axis "
                                          "{} ({}): bonds would wrap around the box", s.delta, kAxes[a], (hi - lo) - (ohi - olo)));
  }
}

void read_time(const DeckNode& root, MechanicsSpec& s) {
  DeckNode t = root.child("time");
  s.time.integrator = t.choice("integrator");
  s.time.t_final = t.number("t_final");
  s.time.safety = t.number("safety");
  s.time.force_dt = t.boolean("force_dt");
  const std::string dt = t.string("dt");
  if (dt == "auto") {
    s.time.dt_auto = true;
  } else {
    s.time.dt_auto = false;
    try {
      std::size_t pos = 0;
      s.time.dt = std::stod(dt, &pos);
      if (pos != dt.size()) throw std::invalid_argument("trailing text");
    } catch (const std::exception&) {
      t.fail_at("dt", fmt::format("expected a number > 0 or auto, got '{}'", dt));
    }
    if (!(s.time.dt > 0) || !std::isfinite(s.time.dt)) t.fail_at("dt", "expected a number > 0 or auto");
  }
  if (!s.steady() && !(s.time.t_final > 0)) t.fail_at("t_final", "a Verlet run needs time.t_final > 0");
  DeckNode sol = root.section("solver");
  s.time.krylov.tol = sol.number("tol");
  s.time.krylov.max_iterations = int(sol.integer("max_iterations"));
  s.time.krylov.restart = int(sol.integer("restart"));
  s.time.static_method = sol.choice("method");
  if (s.time.static_method != "gmres" && !s.steady())
    sol.fail_at("method", "solver.method is for time.integrator: static (verlet has no solve)");
}

void read_outputs(const DeckNode& root, MechanicsSpec& s) {
  DeckNode out = root.section("output");
  engine::read_output_section(out, s.output, s.time.t_final);
  s.output.energy_every = out.integer("energy_every");
  DeckNode fr = root.section("fracture");
  const std::string ax = fr.choice("crack_axis");
  s.crack_axis = ax == "x" ? 0 : ax == "y" ? 1 : 2;
  if (s.crack_axis >= s.dim()) fr.fail_at("crack_axis", "the crack axis must be an axis of the deck");
  s.fracture_max_rounds = int(fr.integer("max_rounds"));
}

void read_backend(const DeckNode& root, MechanicsSpec& s) {
  s.backend_name = root.choice("backend");
  // cuda: not compiled in, or several MPI ranks, is an input error here (as for diffusion); no usable device is a
  // runtime error when the operator makes its cuFFT plans (engine::make_cuda_convolution).
  std::string why;
  s.backend = engine::resolve_backend(s.backend_name, parallel::size(), why);
  if (why.empty() && s.backend == engine::Backend::mpi) {
    if (s.dim() < 2) why = "the mpi backend distributes 2D and 3D decks only (use backend cpu)";
    const std::int64_t planes = s.grid.cells[std::size_t(s.dim() - 1)];
    if (why.empty() && parallel::size() > planes)
      why = fmt::format("{} ranks for {} planes (slabs need ranks <= planes)", parallel::size(), planes);
  }
  if (!why.empty()) root.fail_at("backend", fmt::format("backend {}: {}", s.backend_name, why));
  if (s.precision == engine::Precision::f32 && s.backend == engine::Backend::mpi)
    root.fail_at("precision", "precision: float runs on the cpu and cuda backends only (use precision: double with mpi)");
}

void preflight(const DeckNode& root, MechanicsSpec& s) {
  const int d = s.dim();
  const double N = double(s.grid.nodes()), P = double(s.grid.padded_size());
  double fields = 3.0 * d + 1;                                  // u, v, f, lambda
  if (s.fracture()) fields += 1;                                 // W
  fields += d;                                                   // body force (allocated when any)
  double op = (d + (s.state_based() ? 2 : 1)) + d + d * (d + 1) / 2.0;  // operator spectra S, T, B
  if (s.state_based()) op += d + 1;                                    // a_i, theta
  const bool f32 = s.precision == engine::Precision::f32;
  const double symbols = d * (d + 1) / 2.0 + (s.state_based() ? d : 0) + 1;
  s.memory.phase = "time loop";
  s.memory.add("fields (u, v, f, lambda, W, b)", fields * P * 8.0);
  s.memory.add(f32 ? "operator arrays (float)" : "operator arrays", op * P * (f32 ? 4.0 : 8.0));
  s.memory.add("kernel symbols", symbols * (N / 2.0 + 1) * 8.0);
  if (f32) s.memory.add("kernel symbols (float copies)", (symbols - 1) * (N / 2.0 + 1) * 4.0);
  if (s.steady()) s.memory.add("GMRES basis", double(s.time.krylov.restart + 4) * N * d * 8.0);
  preflight::check_memory(root.child("discretization"), "cells",
                          fmt::format("cells [{}]", fmt::join(std::vector<std::int64_t>(s.grid.cells.begin(), s.grid.cells.begin() + d), ", ")),
                          s.memory, "reduce discretization.cells");
}

void identity(const DeckNode& root, MechanicsSpec& s) {
  YAML::Node id = YAML::Clone(root.yaml());
  id.remove("output");
  id.remove("backend");
  id.remove("threads");
  s.deck_resolved = YAML::Dump(id);
  if (!s.steady() && id["time"].IsMap()) id["time"].remove("t_final");
  s.deck_identity = YAML::Dump(id);
}

void check_expressions(const DeckNode& root, const MechanicsSpec& s) {
  auto finite = [&](const std::vector<Expression>& v, const std::string& key) {
    const std::array<double, 3> p{s.domain.omega_lo[0], s.domain.omega_lo[1], s.domain.omega_lo[2]};
    for (std::size_t c = 0; c < v.size(); ++c) {
      const double x = v[c]({p[0], p[1], p[2], 0.0, 0.0, s.delta, s.material.nu});
      if (!std::isfinite(x))
        root.fail_at(key.substr(0, key.find('.')), fmt::format("{}[{}] = '{}' is not finite at x = Omega's lower corner, t = 0",
                                                               key, c, v[c].text()));
    }
  };
  finite(s.body_force, "body_force");
  finite(s.initial_u, "initial");
  finite(s.initial_v, "initial");
}

}  // namespace

const std::vector<std::string>& mechanics_variables() { return engine::node_variables(); }

void complete(MechanicsSpec& s) {
  MaterialSpec& m = s.material;
  const int d = s.dim();
  const double E = m.E, nu = m.nu;
  if (d == 1) {
    m.mu = E / 3.0;  // the 1D operator is (c q / 2) 3 u'' = E u''
    m.lambda = m.mu;
  } else {
    m.mu = E / (2 * (1 + nu));
    m.lambda = (d == 2 && !m.plane_strain) ? E * nu / (1 - nu * nu) : E * nu / ((1 + nu) * (1 - 2 * nu));
  }
  // Lattice moments with the quadrature weights: m = sum omega |xi|^2 dV, q = (1/3) sum omega xi_1^4 / |xi|^2 dV.
  const Grid& g = s.grid;
  std::array<std::int64_t, 3> R{0, 0, 0};
  for (int a = 0; a < d; ++a)
    R[std::size_t(a)] = std::min<std::int64_t>(g.cells[std::size_t(a)] / 2, std::int64_t(std::ceil(s.delta / g.spacing[std::size_t(a)])) + 1);
  double mh = 0, qh = 0;
  for (std::int64_t l = -R[2]; l <= R[2]; ++l)
    for (std::int64_t j = -R[1]; j <= R[1]; ++j)
      for (std::int64_t i = -R[0]; i <= R[0]; ++i) {
        const double x = double(i) * g.spacing[0], y = d > 1 ? double(j) * g.spacing[1] : 0.0,
                     z = d > 2 ? double(l) * g.spacing[2] : 0.0;
        const double r = std::sqrt(x * x + y * y + z * z);
        if (r == 0 || r > s.delta * (1 + 1e-12)) continue;
        const double w = (m.trapezoid && std::abs(r - s.delta) <= 1e-9 * s.delta) ? 0.5 : 1.0;
        mh += w * r;                       // omega |xi|^2 = w |xi|
        qh += w * x * x * x * x / (r * r * r) / 3.0;
      }
  mh *= g.cell_volume();
  qh *= g.cell_volume();
  const double pi = std::numbers::pi, dl = s.delta;
  s.k.m_cont = d == 3 ? pi * std::pow(dl, 4) : d == 2 ? 2 * pi * std::pow(dl, 3) / 3 : dl * dl;
  s.k.q_cont = d == 3 ? pi * std::pow(dl, 4) / 15 : d == 2 ? pi * std::pow(dl, 3) / 12 : dl * dl / 3;
  s.k.m = m.discrete_normalize ? mh : s.k.m_cont;
  s.k.q = m.discrete_normalize ? qh : s.k.q_cont;
  s.k.c = 2 * m.mu / s.k.q;
  s.k.alpha = s.state_based() ? double(d) * (m.lambda - m.mu) / s.k.m : 0.0;
  // The stability limit of velocity Verlet, 2 / omega_max, from the discrete symbol of the periodic lattice.
  MechanicsSpec tmp = s;
  tmp.planner = engine::Planner::estimate;
  tmp.precision = engine::Precision::f64;  // the stability limit from the double symbol
  tmp.backend = engine::Backend::cpu;       // serial FFTW here on every backend (a cuda deck reads without a device)
  auto dec = engine::make_serial_decomposition(tmp.grid);
  Operator op(tmp, *dec, 1);
  s.k.beta = op.beta();
  s.k.omega_max = op.max_frequency(m.rho);
  s.time.dt_limit = 2.0 / s.k.omega_max;
  if (s.time.dt_auto) s.time.dt = s.steady() ? std::max(s.time.t_final, 1.0) : s.time.safety * s.time.dt_limit;
  if (s.deck_identity.empty()) s.deck_identity = s.deck_resolved = "(built in code)";
}

MechanicsSpec read_spec(const DeckNode& root) {
  root.use_schema(mechanics_schema());
  MechanicsSpec s;
  s.delta = root.number("horizon");
  s.threads = int(root.integer("threads"));
  {
    std::vector<long long> cells = root.child("discretization").integers("cells");
    if (cells.empty() || cells.size() > 3) root.child("discretization").fail_at("cells", "expected 1 to 3 entries, one per axis");
    for (std::size_t a = 0; a < cells.size(); ++a)
      if (cells[a] < 2) root.child("discretization").fail_at("cells", fmt::format("cells[{}] = {}: at least 2 nodes per axis", a, cells[a]));
    s.grid.dim = int(cells.size());
  }
  s.material.model = root.child("material").choice("model") == "state_based" ? MaterialModel::state_based
                                                                             : MaterialModel::bond_based;
  read_grid(root, s, s.grid.dim);
  read_material(root, s);
  read_geometry(root, s);
  engine::require_omega_nodes(root, s.grid, s.domain,
                              "increase discretization.cells, or reduce horizon: the box grows by it");
  read_boundary(root, s);
  check_box(root, s);
  const int dim = s.dim();
  s.body_force = read_vector(root, "body_force", dim);
  DeckNode init = root.section("initial");
  s.initial_u = read_vector(init, "u", dim);
  s.initial_v = read_vector(init, "v", dim);
  s.exact = read_vector(root, "exact", dim, true);
  read_time(root, s);
  read_outputs(root, s);
  s.precision = root.choice("precision") == "float" ? engine::Precision::f32 : engine::Precision::f64;
  if (s.precision == engine::Precision::f32 && s.steady())
    root.fail_at("precision", "precision: float is for time.integrator: verlet (the static GMRES solve needs the double "
                              "operator; use precision: double)");
  // W = lambda/4 [C * (lambda u u) - 2 u.G + B u u] cancels to about (delta/L)^2 of its terms: in float the breaking test
  // and the dissipated energy lose their digits (measured on the glass example: 1 % energy imbalance, +58 % fracture
  // energy against double), so fracture runs in double.
  if (s.precision == engine::Precision::f32 && s.fracture())
    root.fail_at("precision", "precision: float is for elastic runs; with fracture (material.G0) the strain energy density "
                              "W cancels to a few float digits (docs/mechanics.md): use precision: double");
  read_backend(root, s);
  preflight(root, s);
  check_expressions(root, s);
  try {
    complete(s);
  } catch (const std::exception& e) {
    root.fail_at("material", fmt::format("the operator's constants could not be formed: {}", e.what()));
  }
  if (!s.steady() && !s.time.dt_auto && s.time.dt > s.time.dt_limit) {
    if (!s.time.force_dt)
      root.child("time").fail_at("dt", fmt::format("time.dt = {:.6g} exceeds the velocity-Verlet stability limit "
                                                   "2/omega_max = {:.6g} of the discrete symbol (time.force_dt: true "
                                                   "accepts it)", s.time.dt, s.time.dt_limit));
    s.warnings.push_back(fmt::format("time.dt = {:.6g} is above the stability limit {:.6g} (forced)", s.time.dt, s.time.dt_limit));
  }
  if (s.time.t_final / s.time.dt > 1e12) root.child("time").fail_at("dt", "more than 1e12 steps");
  identity(root, s);
  return s;
}

}  // namespace horizon::mechanics
