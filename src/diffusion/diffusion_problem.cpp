// The `problem: diffusion` deck: reading and validation (factory), then the time loop, outputs, checkpoints, signals.
#include "horizon/diffusion/diffusion_problem.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <limits>
#include <optional>
#include <sstream>

#include "horizon/core/expression.hpp"
#include "horizon/core/output.hpp"
#include "horizon/core/version.hpp"
#include "horizon/diffusion/constraints.hpp"
#include "horizon/diffusion/domain.hpp"
#include "horizon/diffusion/fft.hpp"
#include "horizon/diffusion/kernel.hpp"
#include "horizon/diffusion/node_function.hpp"
#include "horizon/diffusion/operator.hpp"
#include "horizon/diffusion/stepper.hpp"
#include "horizon/io/checkpoint.hpp"
#include "horizon/io/field_series.hpp"

namespace horizon {
namespace {

using namespace diffusion;

const char* kAxes = "xyz";

std::atomic<int> g_signal{0};
extern "C" void on_signal(int sig) { g_signal.store(sig); }

std::string fmt_g(double v) { return fmt::format("{:.17g}", v); }

struct KernelSpec {
  KernelType type = KernelType::conic;
  double c = 1;
  std::optional<Expression> expr;
};

class DiffusionProblem final : public Problem {
 public:
  explicit DiffusionProblem(const DeckNode& root) { read(root); }
  std::filesystem::path output_dir() const override { return out_dir_; }
  nlohmann::json run(const OutputDir& out, const RunOptions& options) override;

 private:
  void read(const DeckNode& root);
  void read_face(const DeckNode& node, const std::string& key, Face& f);
  Kernel kernel() const { return Kernel(kspec_.type, delta_, kspec_.c, kspec_.expr); }

  Grid grid_;
  DomainSpec dspec_;
  BoundarySpec bspec_;
  KernelSpec kspec_;
  double nu_ = 1, delta_ = 0;
  std::optional<NonlinearSpec> nonlinear_;
  std::optional<Expression> source_, exact_;
  Expression initial_{"0", node_variables()};
  bool direct_ = false;
  Planner planner_ = Planner::measure;
  ConstraintMethod method_ = ConstraintMethod::ec;
  double penalty_ = 0;
  Integrator integrator_ = Integrator::euler;
  double dt_ = 0, t_final_ = 0, dt_limit_ = 0;
  std::int64_t steps_ = 0;
  std::vector<std::array<double, 3>> probes_;
  std::filesystem::path out_dir_;
  std::int64_t every_ = 0, checkpoint_every_ = 0;
  bool fields_ = true;
  int threads_ = 0;
  std::string deck_text_;
};

Expression node_expr(const DeckNode& n, const std::string& key, const std::string& fallback = "") {
  return fallback.empty() ? read_expression(n, key, node_variables()) : read_expression(n, key, node_variables(), fallback);
}

std::array<double, 3> read_point(const DeckNode& n, const std::string& key, int dim) {
  std::vector<double> v = n.numbers(key);
  if (int(v.size()) != dim) n.fail_at(key, fmt::format("expected {} coordinates (one per axis), got {}", dim, v.size()));
  std::array<double, 3> p{0, 0, 0};
  for (int a = 0; a < dim; ++a) p[a] = v[std::size_t(a)];
  return p;
}

void DiffusionProblem::read_face(const DeckNode& node, const std::string& key, Face& f) {
  DeckNode e = node.child(key);
  if (!e.is_map()) e.fail("expected {type: dirichlet|neumann, value: ...}");
  f.name = key;
  f.type = e.choice("type", {"dirichlet", "neumann"}) == "dirichlet" ? BcType::dirichlet : BcType::neumann;
  f.value = node_expr(e, "value");
}

void DiffusionProblem::read(const DeckNode& root) {
  nu_ = root.number("diffusivity");
  if (!(nu_ > 0)) root.fail_at("diffusivity", "expected a diffusivity nu > 0");
  delta_ = root.number("horizon");
  if (!(delta_ > 0)) root.fail_at("horizon", "expected a horizon delta > 0");
  threads_ = int(root.integer("threads", 0));
  if (threads_ < 0) root.fail_at("threads", "expected 0 (all cores) or a positive thread count");

  // Discretization and the periodic box.
  DeckNode disc = root.child("discretization");
  std::vector<long long> cells = disc.integers("cells");
  if (cells.empty() || cells.size() > 3) disc.fail_at("cells", "expected 1 to 3 entries, one per axis");
  const int dim = int(cells.size());
  for (std::size_t a = 0; a < cells.size(); ++a)
    if (cells[a] < 2) disc.fail_at("cells", fmt::format("cells[{}] = {}: at least 2 nodes per axis", a, cells[a]));
  direct_ = disc.choice("operator", {"fft", "direct"}, "fft") == "direct";
  planner_ = disc.choice("planner", {"measure", "estimate"}, "measure") == "measure" ? Planner::measure : Planner::estimate;

  DeckNode dom = root.child("domain");
  DeckNode om = dom.child("omega");
  dspec_.omega_lo = read_point(om, "lo", dim);
  dspec_.omega_hi = read_point(om, "hi", dim);
  for (int a = 0; a < dim; ++a)
    if (!(dspec_.omega_hi[a] > dspec_.omega_lo[a])) om.fail_at("hi", fmt::format("hi[{}] must exceed lo[{}]", a, a));
  std::array<double, 3> blo{}, bhi{};
  if (auto b = dom.optional_child("box")) {
    blo = read_point(*b, "lo", dim);
    bhi = read_point(*b, "hi", dim);
  } else {
    for (int a = 0; a < dim; ++a) {
      blo[a] = dspec_.omega_lo[a] - delta_;
      bhi[a] = dspec_.omega_hi[a] + delta_;
    }
    DeckNode bx = dom.section("box");
    bx.set_resolved("lo", YAML::Node(std::vector<double>(blo.begin(), blo.begin() + dim)));
    bx.set_resolved("hi", YAML::Node(std::vector<double>(bhi.begin(), bhi.begin() + dim)));
  }
  dspec_.gamma_complement = dom.choice("gamma", {"layer", "complement"}, "layer") == "complement";
  grid_.dim = dim;
  for (int a = 0; a < dim; ++a) {
    grid_.cells[a] = cells[std::size_t(a)];
    grid_.lo[a] = blo[a];
    grid_.spacing[a] = (bhi[a] - blo[a]) / double(cells[std::size_t(a)]);
    const double L = bhi[a] - blo[a];
    if (!(L > 0)) dom.fail_at("box", fmt::format("box hi[{}] must exceed lo[{}]", a, a));
    if (delta_ < grid_.spacing[a] * (1 - 1e-12))
      root.fail_at("horizon", fmt::format("horizon {} is not resolved on axis {}: smaller than the spacing {} "
                                          "(increase discretization.cells)", delta_, kAxes[a], grid_.spacing[a]));
    if (2 * delta_ >= L)
      root.fail_at("horizon", fmt::format("horizon {} is wider than the periodic box allows on axis {} "
                                          "(box length {}: need 2 delta < length)", delta_, kAxes[a], L));
    const double tol = 1e-9 * grid_.spacing[a];
    if (dspec_.omega_lo[a] - delta_ < blo[a] - tol || dspec_.omega_hi[a] + delta_ > bhi[a] + tol)
      root.fail_at("horizon", fmt::format("horizon {} is wider than the box allows on axis {}: Omega grown by the "
                                          "horizon, [{}, {}], must lie in the box [{}, {}]", delta_, kAxes[a],
                                          dspec_.omega_lo[a] - delta_, dspec_.omega_hi[a] + delta_, blo[a], bhi[a]));
  }

  // Cutouts and their faces.
  if (auto cuts = dom.optional_child("cutouts")) {
    if (!cuts->is_sequence()) cuts->fail("expected a list of shapes");
    for (std::size_t i = 0; i < cuts->size(); ++i) {
      DeckNode c = cuts->at(i);
      Shape s;
      std::string shape = c.choice("shape", {"box", "sphere", "cylinder"});
      std::vector<Face> faces;
      std::vector<std::string> names;
      if (shape == "box") {
        s.type = Shape::Type::box;
        s.lo = read_point(c, "lo", dim);
        s.hi = read_point(c, "hi", dim);
        for (int a = 0; a < dim; ++a) {
          names.push_back(fmt::format("{}-", kAxes[a]));
          names.push_back(fmt::format("{}+", kAxes[a]));
        }
      } else if (shape == "sphere") {
        s.type = Shape::Type::sphere;
        s.center = read_point(c, "center", dim);
        s.radius = c.number("radius");
      } else {
        s.type = Shape::Type::cylinder;
        if (dim != 3) c.fail_at("shape", "a cylinder needs a 3D deck");
        s.center = read_point(c, "center", dim);
        s.radius = c.number("radius");
        s.half_length = c.number("half_length");
        std::string ax = c.choice("axis", {"x", "y", "z"}, "z");
        s.axis = ax == "x" ? 0 : ax == "y" ? 1 : 2;
        names = {"top", "bottom"};
      }
      if (s.type != Shape::Type::box && !(s.radius > 0)) c.fail_at("radius", "expected a radius > 0");
      if (auto bc = c.optional_child("boundary")) {
        for (const auto& key : bc->keys()) {
          if (std::find(names.begin(), names.end(), key) == names.end()) {
            std::string why = shape == "cylinder" && key == "side"
                                  ? "the lateral face of a cylinder cutout cannot carry a local condition "
                                    "(paper 5.3; its Gamma nodes take the nearer of top/bottom)"
                                  : fmt::format("a {} cutout has no face '{}' (faces: {})", shape, key,
                                                names.empty() ? std::string("none") : fmt::format("{}", fmt::join(names, ", ")));
            bc->fail_at(key, why);
          }
          Face f;
          read_face(*bc, key, f);
          if (shape == "box") {
            int a = int(std::string(kAxes).find(key[0]));
            f.axis = a;
            bool lo = key[1] == '-';
            f.position = lo ? s.lo[a] : s.hi[a];
            f.sign = lo ? +1 : -1;  // Omega's outward normal points into the cutout
          } else {
            f.axis = s.axis;
            bool top = key == "top";
            f.position = s.center[s.axis] + (top ? s.half_length : -s.half_length);
            f.sign = top ? -1 : +1;
          }
          faces.push_back(std::move(f));
        }
      }
      dspec_.cutouts.push_back(s);
      bspec_.cutout_faces.push_back(std::move(faces));
      (void)names;
    }
  }

  // Boundary data.
  DeckNode bnd = root.child("boundary");
  if (!bnd.is_map()) bnd.fail("expected a map: volume: EXPR, or face conditions x-, x+, ...");
  bspec_.mirror = bnd.choice("mirror", {"interpolate", "nearest"}, "interpolate") == "nearest" ? Mirror::nearest
                                                                                              : Mirror::interpolate;
  std::vector<std::string> outer;
  for (int a = 0; a < dim; ++a) {
    outer.push_back(fmt::format("{}-", kAxes[a]));
    outer.push_back(fmt::format("{}+", kAxes[a]));
  }
  if (bnd.has("volume")) {
    bspec_.volume = node_expr(bnd, "volume");
    for (const auto& key : bnd.keys())
      if (key != "volume" && key != "mirror")
        bnd.fail_at(key, "give either boundary.volume (g on all of Gamma) or local face conditions, not both");
    for (std::size_t c = 0; c < bspec_.cutout_faces.size(); ++c)
      if (!bspec_.cutout_faces[c].empty())
        dom.fail_at("cutouts", "cutout face conditions cannot be combined with boundary.volume");
  } else {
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
      bool lo = key[1] == '-';
      f.position = lo ? dspec_.omega_lo[f.axis] : dspec_.omega_hi[f.axis];
      f.sign = lo ? -1 : +1;
      bspec_.outer.push_back(std::move(f));
    }
    for (std::size_t c = 0; c < dspec_.cutouts.size(); ++c) {
      const Shape& s = dspec_.cutouts[c];
      std::size_t need = s.type == Shape::Type::box ? std::size_t(2 * dim) : s.type == Shape::Type::cylinder ? 2 : 0;
      if (s.type == Shape::Type::sphere)
        dom.fail_at("cutouts", fmt::format("cutout {} is a sphere: local conditions on curved faces are not supported; "
                                           "use boundary.volume", c));
      if (bspec_.cutout_faces[c].size() != need)
        dom.fail_at("cutouts", fmt::format("cutout {} needs a condition on each of its {} faces (boundary: ...)", c, need));
    }
  }

  // Kernel and the optional nonlinear factors.
  DeckNode k = root.child("kernel");
  std::string kt = k.choice("type", diffusion_kernels());
  kspec_.type = kt == "conic" ? KernelType::conic : kt == "constant" ? KernelType::constant
              : kt == "inverse_square" ? KernelType::inverse_square : KernelType::expression;
  if (kspec_.type == KernelType::expression) {
    kspec_.expr = read_expression(k, "mu", {"r", "delta"});
  } else {
    Expression c = read_expression(k, "c", {"delta"}, "1");
    kspec_.c = c({delta_});
    if (!std::isfinite(kspec_.c) || kspec_.c <= 0) k.fail_at("c", fmt::format("kernel constant c = {}: expected > 0", kspec_.c));
  }
  if (auto nl = root.optional_child("nonlinear")) {
    nonlinear_ = NonlinearSpec{node_expr(*nl, "f"), node_expr(*nl, "h", "u")};
  }
  initial_ = node_expr(root, "initial", "0");
  if (root.has("source")) source_ = node_expr(root, "source");
  if (root.has("exact")) exact_ = node_expr(root, "exact");

  // Constraint method.
  DeckNode con = root.section("constraint");
  method_ = con.choice("method", {"ec", "vp"}, "ec") == "ec" ? ConstraintMethod::ec : ConstraintMethod::vp;

  // Time.
  DeckNode tm = root.child("time");
  integrator_ = tm.choice("integrator", diffusion_integrators(), "euler") == "euler" ? Integrator::euler : Integrator::rk4;
  t_final_ = tm.number("t_final");
  if (!(t_final_ > 0)) tm.fail_at("t_final", "expected t_final > 0");
  bool force = tm.boolean("force_dt", false);
  double safety = tm.number("safety", 0.9);
  if (!(safety > 0 && safety <= 1)) tm.fail_at("safety", "expected 0 < safety <= 1");
  std::string dt_text = tm.scalar_text("dt", "auto");
  if (method_ == ConstraintMethod::vp) {
    if (!con.has("penalty")) con.fail_at("penalty", "constraint.method vp needs constraint.penalty (epsilon > 0)");
    penalty_ = con.number("penalty");
    if (!(penalty_ > 0)) con.fail_at("penalty", "expected a penalty epsilon > 0");
  } else if (con.has("penalty")) {
    con.fail_at("penalty", "constraint.penalty applies only to constraint.method: vp");
  }
  double factor = 1;
  if (nonlinear_) {  // F = max|f| max|h| over the nodes at t = 0 with u0 (a heuristic for the linearised rate)
    NodeFunction u0(initial_, grid_, delta_, nu_, 1);
    NodeFunction f(nonlinear_->f, grid_, delta_, nu_, 1), h(nonlinear_->h, grid_, delta_, nu_, 1);
    std::vector<double> u(std::size_t(grid_.padded_size())), fv(u.size()), hv(u.size());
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
  const double rate = stiffness_rate(grid_, kernel(), nu_, factor, method_, penalty_);
  dt_limit_ = stability_constant(integrator_) / rate;
  if (dt_text == "auto") {
    dt_ = safety * dt_limit_;
    tm.set_resolved("dt", YAML::Node(dt_));
  } else {
    dt_ = tm.number("dt");
    if (!(dt_ > 0)) tm.fail_at("dt", "expected dt > 0 or auto");
    if (dt_ > dt_limit_ && !force)
      tm.fail_at("dt", fmt::format("dt = {} is above the stability limit {:.6g} of {} for this kernel and grid "
                                   "(dt nu (beta^N - min mu_hat) <= {}); use a smaller dt, dt: auto, or time.force_dt: true",
                                   dt_, dt_limit_, integrator_ == Integrator::euler ? "forward Euler" : "RK4",
                                   stability_constant(integrator_)));
  }
  steps_ = std::int64_t(std::ceil(t_final_ / dt_ - 1e-9));  // "while t^n < t_max" (App. C)
  if (steps_ < 1) steps_ = 1;

  // Probes.
  if (auto pr = root.optional_child("probes")) {
    if (!pr->is_sequence()) pr->fail("expected a list of points, e.g. [[0.5], [0.2]]");
    for (std::size_t i = 0; i < pr->size(); ++i) {
      DeckNode p = pr->at(i);
      if (!p.is_sequence() || int(p.size()) != dim) p.fail(fmt::format("expected a point with {} coordinates", dim));
      std::array<double, 3> x{0, 0, 0};
      for (int a = 0; a < dim; ++a) {
        x[a] = p.at(std::size_t(a)).as_number();
        if (x[a] < blo[a] || x[a] > bhi[a]) p.fail(fmt::format("probe outside the box on axis {}", kAxes[a]));
      }
      probes_.push_back(x);
    }
    pr->mark_all_known();
  }

  DeckNode out = root.section("output");
  out_dir_ = out.string("dir", "out/diffusion");
  if (out_dir_.empty()) out.fail_at("dir", "expected a directory name");
  every_ = out.integer("every", 0);
  checkpoint_every_ = out.integer("checkpoint_every", 0);
  if (every_ < 0) out.fail_at("every", "expected a step count >= 0 (0: initial and final only)");
  if (checkpoint_every_ < 0) out.fail_at("checkpoint_every", "expected a step count >= 0 (0: none)");
  fields_ = out.boolean("fields", true);
  // The identity a checkpoint is checked against: the resolved deck without its output settings.
  YAML::Node id = YAML::Clone(root.yaml());
  id.remove("output");
  deck_text_ = YAML::Dump(id);
}

std::int64_t nearest_node(const Grid& g, const std::array<double, 3>& x) {
  std::int64_t idx[3] = {0, 0, 0};
  for (int a = 0; a < g.dim; ++a) {
    std::int64_t q = std::llround((x[a] - g.lo[a]) / g.spacing[a]);
    idx[a] = ((q % g.cells[a]) + g.cells[a]) % g.cells[a];
  }
  return g.padded_index(idx[0], idx[1], idx[2]);
}

nlohmann::json DiffusionProblem::run(const OutputDir& out, const RunOptions& options) {
  const auto t_start = std::chrono::steady_clock::now();
  const int threads = options.threads > 0 ? options.threads : threads_;
  const Grid& g = grid_;
  std::optional<io::Checkpoint> resume;
  if (options.restart) {
    resume = io::read_checkpoint(*options.restart);
    if (resume->strings["deck"] != deck_text_)
      throw RuntimeError(fmt::format("{}: the checkpoint was written by a different deck", options.restart->string()));
    import_fft_wisdom(resume->strings["fftw_wisdom"]);
  }

  Kernel k = kernel();
  Domain dom = build_domain(g, dspec_, delta_, threads);
  if (dom.omega.empty()) throw RuntimeError("Omega holds no node: refine discretization.cells");
  Constraints cons(g, dspec_, dom, bspec_, delta_, nu_, threads);
  std::optional<NodeFunction> src;
  if (source_) src.emplace(*source_, g, delta_, nu_, threads);
  std::unique_ptr<Operator> op;
  std::unique_ptr<Stepper> stepper;
  const bool fused = !direct_ && !nonlinear_ && method_ == ConstraintMethod::ec && integrator_ == Integrator::euler;
  if (fused) {
    stepper = make_fused_euler_ec(g, k, nu_, dom, cons, src ? &*src : nullptr, dt_, threads, planner_);
  } else {
    op = direct_ ? make_direct_operator(g, k, nu_, nonlinear_, threads)
                 : make_fft_operator(g, k, nu_, nonlinear_, threads, planner_);
    StepperConfig cfg{integrator_, method_, dt_, penalty_, threads};
    stepper = make_stepper(g, *op, dom, cons, src ? &*src : nullptr, cfg);
  }
  const double beta = discrete_beta(g, k);

  AlignedBuffer u(g.padded_size());
  NodeFunction u0(initial_, g, delta_, nu_, threads);
  std::vector<double> scratch(std::size_t(g.padded_size()), 0.0);
  u0.evaluate(nullptr, 0.0, scratch.data());
  double u0_norm = 0;
  for (std::int64_t n : dom.omega) u0_norm = std::max(u0_norm, std::abs(scratch[std::size_t(n)]));
  std::optional<NodeFunction> exact;
  if (exact_) exact.emplace(*exact_, g, delta_, nu_, threads);

  std::int64_t n0 = 0;
  double max_err = 0;
  if (resume) {
    const auto& a = resume->arrays["u"];
    if (std::int64_t(a.size()) != g.nodes()) throw RuntimeError("checkpoint field size does not match the grid");
    for (std::int64_t l = 0, q = 0; l < g.cells[2]; ++l)
      for (std::int64_t j = 0; j < g.cells[1]; ++j)
        for (std::int64_t i = 0; i < g.cells[0]; ++i) u[g.padded_index(i, j, l)] = a[std::size_t(q++)];
    n0 = resume->integers["step"];
    max_err = resume->scalars["max_relative_error"];
    u0_norm = resume->scalars["u0_norm"];
    stepper->resume(u.data());
  } else {
    for (std::int64_t n : dom.omega) u[n] = scratch[std::size_t(n)];
    stepper->initialize(u.data(), 0.0);
  }

  std::vector<std::int64_t> probe_idx;
  for (const auto& p : probes_) probe_idx.push_back(nearest_node(g, p));
  std::ostringstream probe_csv;
  probe_csv << "step,t";
  for (std::size_t p = 0; p < probes_.size(); ++p) probe_csv << ",u" << p;
  probe_csv << '\n';

  std::optional<io::FieldSeriesWriter> series;
  if (g.dim > 1 && fields_) series.emplace(out.path(), "fields", g);
  nlohmann::json outputs = nlohmann::json::array();
  nlohmann::json error_history = nlohmann::json::array();

  auto error_now = [&](double t) {
    exact->evaluate_at(dom.omega, nullptr, t, scratch.data());
    double e = 0;
    for (std::int64_t n : dom.omega) e = std::max(e, std::abs(u[n] - scratch[std::size_t(n)]));
    return u0_norm > 0 ? e / u0_norm : e;
  };
  auto write_output = [&](std::int64_t step, double t) {
    if (!fields_) return;
    if (exact) exact->evaluate(nullptr, t, scratch.data());
    if (g.dim == 1) {
      std::ostringstream csv;
      csv << (exact ? "x,u,u_exact,error,in_omega\n" : "x,u,in_omega\n");
      for (std::int64_t i = 0; i < g.cells[0]; ++i) {
        csv << fmt_g(g.coord(0, i)) << ',' << fmt_g(u[i]);
        if (exact) csv << ',' << fmt_g(scratch[std::size_t(i)]) << ',' << fmt_g(u[i] - scratch[std::size_t(i)]);
        csv << ',' << (dom.kind[std::size_t(i)] == NodeKind::omega ? 1 : 0) << '\n';
      }
      std::string name = fmt::format("field_{:06d}.csv", step);
      out.write(name, csv.str());
      outputs.push_back({{"step", step}, {"t", t}, {"file", name}});
    } else {
      std::vector<double> err;
      std::vector<io::FieldView> views{{"u", u.data(), g.padded_x()}, {"omega", dom.chi.data(), g.padded_x()}};
      if (exact) {
        err.assign(scratch.size(), 0.0);
        for (std::int64_t n : dom.omega) err[std::size_t(n)] = (u[n] - scratch[std::size_t(n)]) / (u0_norm > 0 ? u0_norm : 1);
        views.push_back({"error", err.data(), g.padded_x()});
      }
      series->write(t, views);
      outputs.push_back({{"step", step}, {"t", t}, {"file", "fields.xmf"}});
    }
  };
  auto checkpoint = [&](std::int64_t step, const std::string& name) {
    io::Checkpoint c;
    std::vector<double> packed(std::size_t(g.nodes()));
    for (std::int64_t l = 0, q = 0; l < g.cells[2]; ++l)
      for (std::int64_t j = 0; j < g.cells[1]; ++j)
        for (std::int64_t i = 0; i < g.cells[0]; ++i) packed[std::size_t(q++)] = u[g.padded_index(i, j, l)];
    c.arrays["u"] = std::move(packed);
    c.integers["step"] = step;
    c.scalars["time"] = double(step) * dt_;
    c.scalars["max_relative_error"] = max_err;
    c.scalars["u0_norm"] = u0_norm;
    c.strings["deck"] = deck_text_;
    c.strings["fftw_wisdom"] = export_fft_wisdom();
    c.strings["horizon_version"] = version();
    io::write_checkpoint(out.file(name), c);
  };
  auto record_probes = [&](std::int64_t step, double t) {
    if (probe_idx.empty()) return;
    probe_csv << step << ',' << fmt_g(t);
    for (auto n : probe_idx) probe_csv << ',' << fmt_g(u[n]);
    probe_csv << '\n';
  };

  if (!resume) {
    write_output(0, 0.0);
    record_probes(0, 0.0);
    if (exact) error_history.push_back({{"step", 0}, {"t", 0.0}, {"error", 0.0}});
  }

  g_signal.store(0);
  auto old_int = std::signal(SIGINT, on_signal);
  auto old_term = std::signal(SIGTERM, on_signal);
  const bool progress = !options.quiet && isatty(2);
  auto last_report = std::chrono::steady_clock::now();
  const auto loop_start = last_report;
  std::int64_t n = n0;
  int sig = 0;
  std::string checkpoint_file;
  for (; n < steps_; ++n) {
    stepper->step(u.data(), n);
    const std::int64_t s = n + 1;
    const double t = double(s) * dt_;
    if (exact) {
      double e = error_now(t);
      if (!std::isfinite(e)) throw RuntimeError(fmt::format("the solution blew up at step {} (t = {})", s, t));
      max_err = std::max(max_err, e);
      if (every_ > 0 && s % every_ == 0) error_history.push_back({{"step", s}, {"t", t}, {"error", e}});
    }
    record_probes(s, t);
    if (every_ > 0 && s % every_ == 0 && s != steps_) write_output(s, t);
    if (checkpoint_every_ > 0 && s % checkpoint_every_ == 0) {
      checkpoint_file = fmt::format("checkpoint_{:06d}.h5", s);
      checkpoint(s, checkpoint_file);
    }
    if (progress) {
      auto now = std::chrono::steady_clock::now();
      if (std::chrono::duration<double>(now - last_report).count() > 0.5 || s == steps_) {
        last_report = now;
        double el = std::chrono::duration<double>(now - loop_start).count();
        double rate = double(s - n0) / std::max(el, 1e-9);
        std::fprintf(stderr, "\rhorizon: step %lld/%lld  t = %.6g  %.1f steps/s  ETA %.0f s   ", (long long)s,
                     (long long)steps_, t, rate, double(steps_ - s) / std::max(rate, 1e-9));
        if (s == steps_) std::fprintf(stderr, "\n");
      }
    }
    if ((sig = g_signal.load()) != 0) {
      ++n;
      break;
    }
  }
  std::signal(SIGINT, old_int);
  std::signal(SIGTERM, old_term);
  if (progress && sig) std::fprintf(stderr, "\n");
  const std::int64_t done = n;
  const double t_end = double(done) * dt_;

  nlohmann::json summary;
  summary["problem"] = "diffusion";
  if (sig) {
    checkpoint_file = "checkpoint_interrupted.h5";
    checkpoint(done, checkpoint_file);
    summary["status"] = "interrupted";
    summary["exit_code"] = sig == SIGINT ? int(kExitSigint) : int(kExitSigterm);
  } else {
    summary["status"] = "completed";
    write_output(done, t_end);
    if (checkpoint_every_ > 0 && done % checkpoint_every_ != 0) {
      checkpoint_file = fmt::format("checkpoint_{:06d}.h5", done);
      checkpoint(done, checkpoint_file);
    }
  }
  if (!probe_idx.empty()) out.write("probes.csv", probe_csv.str());
  double mean = 0;
  for (std::int64_t q : dom.omega) mean += u[q];
  mean /= double(dom.omega.size());
  nlohmann::json probes = nlohmann::json::array();
  for (std::size_t p = 0; p < probes_.size(); ++p) {
    std::vector<double> x(probes_[p].begin(), probes_[p].begin() + g.dim);
    probes.push_back({{"x", x}, {"u", u[probe_idx[p]]}});
  }
  summary["steps"] = done;
  summary["steps_total"] = steps_;
  summary["restarted_from_step"] = n0;
  summary["dt"] = dt_;
  summary["dt_limit"] = dt_limit_;
  summary["t_final"] = t_end;
  summary["beta"] = beta;
  summary["beta_eq46_dt"] = 1.0 / (nu_ * beta);
  summary["dimension"] = g.dim;
  summary["cells"] = std::vector<std::int64_t>(g.cells.begin(), g.cells.begin() + g.dim);
  summary["spacing"] = std::vector<double>(g.spacing.begin(), g.spacing.begin() + g.dim);
  summary["m"] = delta_ / g.spacing[0];
  summary["nodes"] = {{"omega", dom.omega.size()}, {"gamma", dom.gamma.size()}, {"gap", dom.gap.size()}};
  summary["operator"] = direct_ ? "direct" : "fft";
  summary["fused_step"] = fused;
  summary["integrator"] = integrator_ == Integrator::euler ? "euler" : "rk4";
  summary["constraint"] = method_ == ConstraintMethod::ec ? "ec" : "vp";
  summary["threads"] = resolve_threads(threads);
  summary["probes"] = probes;
  summary["mean_u"] = mean;
  if (exact) {
    summary["max_relative_error"] = max_err;
    summary["final_relative_error"] = error_now(t_end);
    summary["error_history"] = error_history;
  }
  if (!checkpoint_file.empty()) summary["checkpoint"] = checkpoint_file;
  summary["outputs"] = outputs;
  summary["wall_seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  summary["steps_per_second"] =
      double(done - n0) / std::max(1e-12, std::chrono::duration<double>(std::chrono::steady_clock::now() - loop_start).count());
  return summary;
}

}  // namespace

std::vector<std::string> diffusion_kernels() { return {"conic", "constant", "inverse_square", "expression"}; }
std::vector<std::string> diffusion_operators() { return {"fft", "direct"}; }
std::vector<std::string> diffusion_integrators() { return {"euler", "rk4"}; }

std::unique_ptr<Problem> make_diffusion_problem(const DeckNode& root) { return std::make_unique<DiffusionProblem>(root); }

}  // namespace horizon
