// The mechanics model of the run loop: initial state, energy ledger, fields, crack measures, checkpoints, summary.
#include "horizon/mechanics/model.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "horizon/core/errors.hpp"
#include "horizon/core/output.hpp"
#include "horizon/core/text.hpp"
#include "horizon/io/csv_stream.hpp"

namespace horizon::mechanics {
namespace {
const char* kAxes = "xyz";
const char* kEnergyHeader = "step,t,kinetic,elastic,fracture,external_work,total,shadow,broken_nodes,crack_tip";
}

Model::Model(const MechanicsSpec& spec, int threads, const OutputDir* out) : spec_(spec), threads_(threads), out_(out) {
  sys_ = std::make_unique<System>(spec, make_decomposition(spec), threads);
  stepper_ = spec.steady() ? make_static_stepper(*sys_) : make_verlet_stepper(*sys_);
  const std::int64_t np = sys_->local().padded_size();
  for (int c = 0; c < spec.dim(); ++c) {
    st_.u[std::size_t(c)] = engine::AlignedBuffer(np);
    st_.v[std::size_t(c)] = engine::AlignedBuffer(np);
    st_.f[std::size_t(c)] = engine::AlignedBuffer(np);
    st_.b[std::size_t(c)] = engine::AlignedBuffer(np);
  }
  st_.lambda = engine::AlignedBuffer(np);
  st_.W = engine::AlignedBuffer(np);
  energy_csv_ = std::string(kEnergyHeader) + "\n";
}

Model::~Model() = default;

void Model::start() {
  const Grid& g = sys_->local();
  const auto& omega = sys_->domain().omega;
  for (int c = 0; c < spec_.dim(); ++c) {
    engine::NodeFunction u0(spec_.initial_u[std::size_t(c)], g, spec_.delta, spec_.material.nu, threads_);
    engine::NodeFunction v0(spec_.initial_v[std::size_t(c)], g, spec_.delta, spec_.material.nu, threads_);
    u0.evaluate_at(omega, nullptr, 0.0, st_.u[std::size_t(c)].data());
    v0.evaluate_at(omega, nullptr, 0.0, st_.v[std::size_t(c)].data());
    for (std::int64_t n : sys_->pinned_nodes()) st_.v[std::size_t(c)][n] = 0.0;
  }
  sys_->initial_mask(st_.lambda.data());
  stepper_->start(&st_, 0.0);
  const auto e = energies(*sys_, st_);
  st_.kinetic = e[0];
  st_.elastic = e[1];
  st_.shadow = st_.kinetic + st_.elastic;
  energy0_ = st_.kinetic + st_.elastic;
  tip0_ = crack_tip();
  energy_row(0, 0.0);
}

void Model::restore(const io::Checkpoint& c) {
  const auto& dec = sys_->decomposition();
  for (int k = 0; k < spec_.dim(); ++k) {
    dec.scatter(c.arrays.at(fmt::format("u{}", kAxes[k])), st_.u[std::size_t(k)].data());
    dec.scatter(c.arrays.at(fmt::format("v{}", kAxes[k])), st_.v[std::size_t(k)].data());
  }
  sys_->initial_mask(st_.lambda.data());  // Gamma and void entries; Omega entries from the checkpoint
  {
    std::vector<double> lam(std::size_t(sys_->local().padded_size()), 0.0);
    dec.scatter(c.arrays.at("lambda"), lam.data());
    for (std::int64_t n : sys_->domain().omega) st_.lambda[n] = lam[std::size_t(n)];
  }
  st_.fracture = c.scalars.at("energy_fracture");
  st_.external_work = c.scalars.at("energy_external_work");
  st_.broken_nodes = c.integers.at("broken_nodes");
  energy0_ = c.scalars.at("energy_initial");
  tip0_ = c.scalars.at("crack_tip0");
  restarted_ = true;
  restart_t_ = c.scalars.at("time");
  restart_step_ = c.integers.at("step");
  const double fr = st_.fracture, ew = st_.external_work;
  stepper_->resume(&st_, restart_t_);
  st_.fracture = fr;
  st_.external_work = ew;
  const auto e = energies(*sys_, st_);
  st_.kinetic = e[0];
  st_.elastic = e[1];
}

void Model::step(double& t, double& dt) { stepper_->step(&st_, t, dt); }

double Model::crack_tip() {
  if (!spec_.fracture() && spec_.precracks.empty()) return 0.0;
  const int a = spec_.crack_axis;
  double tip = -std::numeric_limits<double>::infinity();
  for (std::int64_t n : sys_->domain().omega)
    if (st_.lambda[n] == 0.0) tip = std::max(tip, sys_->point(n)[std::size_t(a)]);
  tip = sys_->reduction().max(tip);
  return std::isfinite(tip) ? tip : spec_.domain.omega_lo[std::size_t(a)];
}

void Model::energy_row(std::int64_t step, double t) {
  const double total = st_.kinetic + st_.elastic + st_.fracture - st_.external_work;
  if (spec_.fracture() && (last_tip_broken_ != st_.broken_nodes || step == 0)) {  // the tip moves only when nodes break
    last_tip_ = crack_tip();
    last_tip_broken_ = st_.broken_nodes;
  }
  const double tip = spec_.fracture() ? last_tip_ : 0.0;
  if (spec_.fracture() && (tip_history_.empty() || tip != tip_history_.back()[1])) tip_history_.push_back({t, tip});
  energy_csv_ += fmt::format("{},{},{},{},{},{},{},{},{},{}\n", step, text::exact(t), text::exact(st_.kinetic),
                             text::exact(st_.elastic), text::exact(st_.fracture), text::exact(st_.external_work),
                             text::exact(total), text::exact(st_.shadow), st_.broken_nodes, text::exact(tip));
}

std::string Model::after_step(std::int64_t step, double t) {
  if (step % spec_.output.energy_every == 0) energy_row(step, t);
  if (!std::isfinite(st_.kinetic) || !std::isfinite(st_.elastic))
    return fmt::format("the energy is not finite at step {} (t = {:.6g}){}", step, t, not_finite_hint());
  return {};
}

// Why a state may overflow: the explicit step's stability, or (static) loads and constants beyond double's range.
std::string Model::not_finite_hint() const {
  if (spec_.steady())
    return ": the static solve overflowed (check the loads: boundary values, body_force, and the material constants)";
  if (!(spec_.time.dt_limit > 0))
    return fmt::format(": time.dt = {:.6g}; check it, the loads (boundary values, body_force) and the material constants",
                       spec_.time.dt);
  if (spec_.time.dt <= spec_.time.dt_limit)
    return fmt::format(": time.dt = {:.6g} is within the stability limit {:.6g}, so check the loads (boundary values, "
                       "body_force) and the material constants", spec_.time.dt, spec_.time.dt_limit);
  return fmt::format(": time.dt = {:.6g} exceeds the stability limit {:.6g}", spec_.time.dt, spec_.time.dt_limit);
}

std::string Model::check(std::int64_t step, double t) {
  double bad = 0;
  for (std::int64_t n : sys_->domain().omega)
    for (int c = 0; c < spec_.dim(); ++c)
      if (!std::isfinite(st_.u[std::size_t(c)][n])) bad = 1;
  if (sys_->reduction().max(bad) > 0)
    return fmt::format("the displacement is not finite at step {} (t = {:.6g}){}", step, t, not_finite_hint());
  return {};
}

std::string Model::progress() const {
  return fmt::format("E_k {:.3g} E_el {:.3g} E_fr {:.3g}", st_.kinetic, st_.elastic, st_.fracture);
}

void Model::damage(double* out) {
  const std::int64_t np = sys_->local().padded_size();
  std::vector<double> now(std::size_t(np), 0.0), l0(std::size_t(np), 0.0);
  engine::AlignedBuffer lam0(np);
  sys_->initial_mask(lam0.data());
  for (std::int64_t n : sys_->domain().omega) lam0[n] = 1.0;  // bonds at t = 0 without the pre-cracks' breakage
  sys_->op().bond_count(st_.lambda.data(), now.data());
  sys_->op().bond_count(lam0.data(), l0.data());
  std::fill(out, out + np, 0.0);
  for (std::int64_t n : sys_->domain().omega)
    out[n] = st_.lambda[n] == 0.0 ? 1.0 : (l0[std::size_t(n)] > 0 ? 1.0 - now[std::size_t(n)] / l0[std::size_t(n)] : 0.0);
}

std::array<double, 2> Model::error(double t) {
  double e[2] = {0, 0};
  for (std::int64_t n : sys_->free_nodes()) {
    const auto p = sys_->point(n);
    for (int c = 0; c < spec_.dim(); ++c) {
      const double x = spec_.exact[std::size_t(c)]({p[0], p[1], p[2], 0.0, t, spec_.delta, spec_.material.nu});
      e[0] = std::max(e[0], std::abs(st_.u[std::size_t(c)][n] - x));
      e[1] = std::max(e[1], std::abs(x));
    }
  }
  sys_->reduction().max(e, 2);
  return {e[1] > 0 ? e[0] / e[1] : e[0], e[1]};
}

nlohmann::json Model::write_output(const OutputDir& out, std::int64_t step, double t) {
  nlohmann::json entries = nlohmann::json::array();
  write_history(out);
  if (!spec_.output.fields) return entries;
  const Grid& g = sys_->local();
  const std::int64_t np = g.padded_size(), off = sys_->offset(), px = g.padded_x();
  std::vector<double> dmg(std::size_t(np), 0.0);
  damage(dmg.data());
  if (!spec_.fracture() && !sys_->constrained())
    sys_->op().force_and_energy(st_.uc(), st_.ff(), st_.W.data());  // W for the output only
  const auto& dom = sys_->domain();
  if (g.dim == 1) {
    std::ostringstream csv;
    csv << "x,u_x,v_x,W,damage,in_omega\n";
    for (std::int64_t i = 0; i < g.cells[0]; ++i) {
      const bool om = dom.kind[std::size_t(i)] == engine::NodeKind::omega;
      csv << text::exact(g.coord(0, i)) << ',' << text::exact(st_.u[0][i]) << ',' << text::exact(st_.v[0][i]) << ','
          << text::exact(om ? st_.W[i] : 0.0) << ',' << text::exact(dmg[std::size_t(i)]) << ',' << (om ? 1 : 0) << '\n';
    }
    const std::string name = fmt::format("fields_{:06d}.csv", step);
    out.write(name, csv.str());
    entries.push_back({{"step", step}, {"t", t}, {"file", name}});
    return entries;
  }
  if (!series_) series_ = sys_->decomposition().field_writer(out, "fields", restarted_, restart_t_);
  auto in_omega = [&](std::int64_t n) { return dom.kind[std::size_t(off + n)] == engine::NodeKind::omega ? 1.0 : 0.0; };
  std::vector<io::FieldView> views{{"omega", nullptr, px, in_omega}};
  std::vector<std::string> names;
  for (int c = 0; c < g.dim; ++c) views.push_back({fmt::format("u_{}", kAxes[c]), st_.u[std::size_t(c)].data() + off, px});
  for (int c = 0; c < g.dim; ++c) views.push_back({fmt::format("v_{}", kAxes[c]), st_.v[std::size_t(c)].data() + off, px});
  std::vector<double> W(std::size_t(np), 0.0);
  for (std::int64_t n : dom.omega) W[std::size_t(n)] = st_.W[n];
  views.push_back({"W", W.data() + off, px});
  views.push_back({"damage", dmg.data() + off, px});
  views.push_back({"lambda", st_.lambda.data() + off, px});
  series_->write(t, views);
  entries.push_back({{"step", step}, {"t", t}, {"file", "fields.xmf"}});
  return entries;
}

// energy_history.csv as it stands (at outputs, checkpoints and the summary, so that a checkpoint's step and an
// interrupted run's last step are on disk). Restarted into a directory holding the run's history, its rows through the
// checkpoint's step come first (a new directory starts at the restart).
void Model::write_history(const OutputDir& out) {
  if (restarted_ && !history_continued_) {
    const std::string header = std::string(kEnergyHeader) + "\n";
    energy_csv_ = io::csv_rows_through(out.file("energy_history.csv"), kEnergyHeader, restart_step_) +
                  energy_csv_.substr(header.size());
    history_continued_ = true;
  }
  out.write("energy_history.csv", energy_csv_);
}

io::Checkpoint Model::checkpoint(double t) {
  (void)t;
  if (out_) write_history(*out_);
  io::Checkpoint c;
  const auto& dec = sys_->decomposition();
  for (int k = 0; k < spec_.dim(); ++k) {
    c.arrays[fmt::format("u{}", kAxes[k])] = dec.gather(st_.u[std::size_t(k)].data());
    c.arrays[fmt::format("v{}", kAxes[k])] = dec.gather(st_.v[std::size_t(k)].data());
  }
  c.arrays["lambda"] = dec.gather(st_.lambda.data());
  c.scalars["energy_fracture"] = st_.fracture;
  c.scalars["energy_external_work"] = st_.external_work;
  c.scalars["energy_initial"] = energy0_;
  c.scalars["crack_tip0"] = tip0_;
  c.integers["broken_nodes"] = st_.broken_nodes;
  return c;
}

// Crack measures on the plane spanned by the crack axis a and the first other axis b (3D: the mid plane of the third):
// per column along a, the runs of newly broken Omega nodes along b; crack_length = sum of runs x h_a (a branch counts
// twice); the branching position = the first column from which >= 2 runs persist for 3 columns.
nlohmann::json Model::crack_measures() {
  const Grid& G = spec_.grid;
  const int d = G.dim, a = spec_.crack_axis;
  nlohmann::json j;
  if (d == 1) return j;
  const int b = a == 0 ? 1 : 0;
  const int c3 = 3 - a - b;
  const auto& dec = sys_->decomposition();
  std::vector<double> lam = dec.gather(st_.lambda.data());
  engine::AlignedBuffer l0(sys_->local().padded_size());
  sys_->initial_mask(l0.data());
  std::vector<double> lam0 = dec.gather(l0.data());
  std::vector<double> om(std::size_t(sys_->local().padded_size()), 0.0);
  for (std::int64_t n : sys_->domain().omega) om[std::size_t(n)] = 1.0;
  std::vector<double> omg = dec.gather(om.data());
  double length = 0, branch = std::numeric_limits<double>::quiet_NaN();
  double max_runs = 0;
  if (sys_->reduction().root()) {
    std::int64_t mid = 0;
    if (d == 3) {
      const double zc = 0.5 * (spec_.domain.omega_lo[std::size_t(c3)] + spec_.domain.omega_hi[std::size_t(c3)]);
      mid = std::clamp<std::int64_t>(std::llround((zc - G.lo[std::size_t(c3)]) / G.spacing[std::size_t(c3)]), 0,
                                     G.cells[std::size_t(c3)] - 1);
    }
    // Runs of broken Omega nodes now, less the runs of the pre-cracks (so that a pre-crack that widens adds nothing).
    std::vector<int> runs(std::size_t(G.cells[std::size_t(a)]), 0);
    for (std::int64_t i = 0; i < G.cells[std::size_t(a)]; ++i) {
      int r[2] = {0, 0};
      for (int when = 0; when < 2; ++when) {
        const std::vector<double>& L = when == 0 ? lam : lam0;
        bool in = false;
        for (std::int64_t k = 0; k < G.cells[std::size_t(b)]; ++k) {
          std::array<std::int64_t, 3> idx{0, 0, 0};
          idx[std::size_t(a)] = i;
          idx[std::size_t(b)] = k;
          if (d == 3) idx[std::size_t(c3)] = mid;
          const std::size_t q = std::size_t(G.packed_index(idx[0], idx[1], idx[2]));
          const bool broken = omg[q] > 0 && L[q] == 0.0;
          if (broken && !in) ++r[when];
          in = broken;
        }
      }
      runs[std::size_t(i)] = std::max(0, r[0] - r[1]);
      length += double(runs[std::size_t(i)]) * G.spacing[std::size_t(a)];
      max_runs = std::max(max_runs, double(runs[std::size_t(i)]));
    }
    for (std::size_t i = 0; i + 2 < runs.size(); ++i)
      if (runs[i] >= 2 && runs[i + 1] >= 2 && runs[i + 2] >= 2) {
        branch = G.coord(a, std::int64_t(i));
        break;
      }
  }
  double v[3] = {length, std::isnan(branch) ? 0.0 : branch, std::isnan(branch) ? 0.0 : 1.0};
  sys_->reduction().sum(v, 3);
  max_runs = sys_->reduction().max(max_runs);
  j["crack_length"] = v[0];
  j["crack_branches_max"] = max_runs;
  j["branching_position"] = v[2] > 0 ? nlohmann::json(v[1]) : nlohmann::json(nullptr);
  return j;
}

nlohmann::json Model::summary(double t) {
  if (out_) write_history(*out_);
  nlohmann::json j;
  const MechanicsSpec& s = spec_;
  const Grid& g = s.grid;
  std::vector<double> dmg(std::size_t(sys_->local().padded_size()), 0.0);
  damage(dmg.data());
  double md = 0;
  for (std::int64_t n : sys_->domain().omega) md = std::max(md, dmg[std::size_t(n)]);
  j["max_damage"] = sys_->reduction().max(md);
  const double total = st_.kinetic + st_.elastic + st_.fracture - st_.external_work;
  j["energy"] = {{"kinetic", st_.kinetic}, {"elastic", st_.elastic}, {"fracture", st_.fracture},
                 {"external_work", st_.external_work}, {"total", total}, {"initial", energy0_},
                 {"shadow", st_.shadow}};
  j["material"] = {{"model", s.state_based() ? "state_based" : "bond_based"}, {"E", s.material.E}, {"nu", s.material.nu},
                   {"rho", s.material.rho}, {"lame_lambda", s.material.lambda}, {"lame_mu", s.material.mu},
                   {"plane", g.dim == 2 ? (s.material.plane_strain ? "strain" : "stress") : "none"},
                   {"normalize", s.material.discrete_normalize ? "discrete" : "continuum"},
                   {"quadrature", s.material.trapezoid ? "trapezoid" : "full"}};
  if (s.material.G0) {
    j["material"]["G0"] = *s.material.G0;
    j["w_critical"] = s.w_critical();
  }
  j["constants"] = {{"c", s.k.c}, {"alpha", s.k.alpha}, {"m", s.k.m}, {"q", s.k.q}, {"m_continuum", s.k.m_cont},
                    {"q_continuum", s.k.q_cont}, {"beta", s.k.beta}, {"omega_max", s.k.omega_max}};
  j["dt_limit"] = s.time.dt_limit;
  j["dimension"] = g.dim;
  j["cells"] = std::vector<std::int64_t>(g.cells.begin(), g.cells.begin() + g.dim);
  j["spacing"] = std::vector<double>(g.spacing.begin(), g.spacing.begin() + g.dim);
  j["m"] = s.delta / g.spacing[0];
  std::int64_t counts[4] = {std::int64_t(sys_->domain().omega.size()), std::int64_t(sys_->domain().gamma.size()),
                            std::int64_t(sys_->domain().gap.size()), std::int64_t(sys_->pinned_nodes().size())};
  sys_->reduction().sum(counts, 4);
  j["nodes"] = {{"omega", counts[0]}, {"gamma", counts[1]}, {"gap", counts[2]}, {"pinned", counts[3]}};
  j["integrator"] = s.time.integrator;
  j["threads"] = threads_;
  j["precision"] = engine::precision_name(s.precision);
  j["backend"] = engine::backend_name(s.backend);
  nlohmann::json dec = sys_->decomposition().describe();
  for (auto it = dec.begin(); it != dec.end(); ++it) j[it.key()] = it.value();
  j["memory_estimate_bytes"] = s.memory.bytes();
  j["fft_pairs"] = sys_->op().fft_pairs();
  j["step_cost"] = sys_->step_cost();
  j["broken_nodes"] = st_.broken_nodes;
  if (!s.warnings.empty()) j["warnings"] = s.warnings;
  if (!s.exact.empty()) {
    const auto e = error(t);
    j["max_relative_error"] = e[0];
    j["exact_max"] = e[1];
  }
  if (s.fracture() || !s.precracks.empty() || !s.domain.cutouts.empty()) {
    nlohmann::json c = crack_measures();
    for (auto it = c.begin(); it != c.end(); ++it) j[it.key()] = it.value();
  }
  if (s.fracture()) {
    const double tip = crack_tip();
    j["crack_tip"] = tip;
    j["crack_growth"] = tip - tip0_;
    // Speed: the tip's advance over the time it moved (first to last change of the tip in the energy rows).
    if (tip_history_.size() >= 2) {
      const auto& f = tip_history_[1];
      const auto& l = tip_history_.back();
      j["crack_speed_mean"] = l[0] > f[0] ? (l[1] - f[1]) / (l[0] - f[0]) : 0.0;
      j["crack_started_at"] = f[0];
      nlohmann::json h = nlohmann::json::array();
      for (const auto& p : tip_history_) h.push_back({p[0], p[1]});
      j["crack_tip_history"] = h;
    }
  }
  return j;
}

}  // namespace horizon::mechanics
