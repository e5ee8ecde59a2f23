// Mechanics steppers on engine::BasicStepper: velocity Verlet with node-damage fracture and energy ledger; the static GMRES solve.
#include <algorithm>
#include <chrono>
#include <cmath>

#include <omp.h>

#include "horizon/core/errors.hpp"
#include "horizon/engine/krylov.hpp"
#include "horizon/mechanics/system.hpp"

namespace horizon::mechanics {

std::array<double, 2> energies(System& sys, State& st) {
  const double dv = sys.local().cell_volume(), rho = sys.spec().material.rho;
  double e[2] = {0, 0};
  if (sys.constrained()) sys.op().force_and_energy(st.uc(), st.ff(), st.W.data());
  for (std::int64_t n : sys.domain().omega) {
    for (int c = 0; c < sys.dim(); ++c) {
      e[0] += 0.5 * rho * st.v[std::size_t(c)][n] * st.v[std::size_t(c)][n] * dv;
      if (!sys.constrained()) e[1] -= 0.5 * st.u[std::size_t(c)][n] * st.f[std::size_t(c)][n] * dv;
    }
    if (sys.constrained()) e[1] += st.W[n] * dv;
  }
  sys.reduction().sum(e, 2);
  return {e[0], e[1]};
}

namespace {

// PeriFast's node criterion on this rank's Omega nodes: lambda = 0 where W >= W_c (W current); returns how many broke.
std::int64_t break_nodes(const System& sys, State& s) {
  const double wc = sys.spec().w_critical();
  std::int64_t broken = 0;
  for (std::int64_t n : sys.domain().omega)
    if (s.lambda[n] != 0.0 && s.W[n] >= wc) {
      s.lambda[n] = 0.0;
      ++broken;
    }
  return broken;
}

// Partial sums of the second kick (per thread; padded to a cache line so that threads do not share one).
struct alignas(64) KickSums {
  double kin = 0, work = 0, uf = 0, ff = 0, ws = 0;
  std::int64_t broken = 0;
  KickSums& operator+=(const KickSums& o) {
    kin += o.kin;
    work += o.work;
    uf += o.uf;
    ff += o.ff;
    ws += o.ws;
    broken += o.broken;
    return *this;
  }
};

class Verlet final : public Stepper {
 public:
  explicit Verlet(System& sys) : sys_(sys) {}

  void start(State* s, double t0) override {
    resume(s, t0);
    s->fracture = 0;
    s->external_work = 0;
  }

  void resume(State* s, double t0) override {
    build_runs();
    sys_.set_time(t0);
    sys_.constrain(s->uf());
    sys_.op().set_mask(s->lambda.data());
    evaluate(*s, t0);
    mark_body_runs(*s);
  }

  void step(State* s, double& t, double& dt) override {
    const auto clock0 = std::chrono::steady_clock::now();
    const double fft0 = sys_.op().fft_seconds();
    const double h = dt, rho = sys_.spec().material.rho;
    // Kick and drift over the runs of consecutive free nodes (the body force's work over both halves of the drift
    // and the second kick's sums accumulate per thread). (Riding on the force's first pass instead, row by row before
    // it reads u, was measured slower: more streams in one pass.)
    for (KickSums& a : per_thread_) a = KickSums{};
    thread_shares([&](int tid, std::int64_t r0, std::int64_t r1) { drift(*s, h, r0, r1, per_thread_[std::size_t(tid)].work); });
    sys_.set_time(t + h);
    sys_.constrain(s->uf(), /*lambda_zero=*/true);
    // When the free nodes are all of Omega (no pinned node on any rank) the second kick, the energy sums (-1/2 u.f or
    // W, |f|^2) and, with fracture, the breaking test ride on the force's last pass, row by row while f is in cache
    // (Operator RowHook); else they are a pass of their own after it.
    const bool fused = fused_;
    const bool fracture = sys_.spec().fracture();
    if (fused) {
      const RowHook after = [&](int thread, std::int64_t begin, std::int64_t end) {
        const auto [first, last] = runs_in(begin, end);
        if (last > first) kick(*s, h, first, last, true, per_thread_[std::size_t(thread)]);
      };
      evaluate(*s, t + h, false, &after);
    } else {
      evaluate(*s, t + h, true);
      thread_shares([&](int tid, std::int64_t r0, std::int64_t r1) { kick(*s, h, r0, r1, false, per_thread_[std::size_t(tid)]); });
    }
    KickSums sum;
    for (const KickSums& a : per_thread_) sum += a;
    const double dv = sys_.local().cell_volume();
    double e[5] = {sum.kin * dv, sum.work * dv, sum.uf * dv, sum.ff * dv, sum.ws * dv};
    sys_.reduction().sum(e, 5);
    s->kinetic = e[0];
    s->external_work += e[1];
    const bool with_w = fracture || sys_.constrained();
    if (fused) {
      s->elastic = with_w ? e[4] : e[2];
      force_norm2_ = e[3];
    }
    s->shadow = s->kinetic + s->elastic - h * h / (8.0 * rho) * force_norm2_;
    if (fracture) damage_update(*s, fused ? &sum.broken : nullptr);
    t = t + h;
    ++steps_;
    step_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - clock0).count();
    step_fft_seconds_ += sys_.op().fft_seconds() - fft0;
  }

  engine::StepperCounts counts() const override { return {0, applies_}; }
  nlohmann::json report() const override {
    return {{"integrator", "verlet"}, {"fft_pairs", sys_.op().fft_pairs()},
            {"fft_pairs_per_step", steps_ ? sys_.op().fft_pairs() / double(steps_) : 0.0},
            {"mask_updates", mask_updates_}, {"step_seconds", step_seconds_}, {"fft_seconds_in_steps", step_fft_seconds_},
            {"step_over_fft", step_fft_seconds_ > 0 ? step_seconds_ / step_fft_seconds_ : 0.0}};
  }

 private:
  // f = F(u; lambda) (and the body force) at time t; W too when fracture is on or the system is constrained; the
  // elastic energy and |f|^2 of the shadow energy.
  // `hook`: a pass riding on the force's last pass (the fused second kick).
  void evaluate(State& s, double t, bool sums = true, const RowHook* hook = nullptr) {
    (void)t;
    if (sys_.has_body_force()) sys_.body_force({s.b[0].data(), s.b[1].data(), s.b[2].data()});
    Operator& op = sys_.op();
    const bool with_w = sys_.spec().fracture() || sys_.constrained();
    if (with_w) op.force_and_energy(s.uc(), s.ff(), s.W.data(), hook);
    else op.force(s.uc(), s.ff(), hook);
    ++applies_;
    if (sums) energy_terms(s, with_w);
    s.has_force = true;
  }

  void energy_terms(State& s, bool with_w) {
    const int d = sys_.dim();
    const auto& omega = sys_.domain().omega;
    const double dv = sys_.local().cell_volume();
    double e[3] = {0, 0, 0};
    for (std::int64_t n : omega) {
      for (int c = 0; c < d; ++c) {
        const double fc = s.f[std::size_t(c)][n];
        e[0] -= 0.5 * s.u[std::size_t(c)][n] * fc * dv;
        e[1] += fc * fc * dv;
      }
      if (with_w) e[2] += s.W[n] * dv;
    }
    sys_.reduction().sum(e, 3);
    s.elastic = with_w ? e[2] : e[0];
    force_norm2_ = e[1];
  }

  // After the step's second kick (so that the kick used the force the elastic energy belongs to): lambda = 0 where
  // W >= W_c; the elastic energy dropped at fixed u is the dissipated energy; F and W are recomputed with the new mask
  // for the next step's first kick.
  // `counted`: the nodes this rank has already broken (in the kick pass), else the test runs here.
  void damage_update(State& s, const std::int64_t* counted) {
    const std::int64_t broken = sys_.reduction().sum(counted ? *counted : break_nodes(sys_, s));
    if (broken == 0) return;
    s.broken_nodes += broken;
    const double before = s.elastic;
    sys_.op().set_mask(s.lambda.data());
    // Without fictitious nodes E = -1/2 sum dV u.f exactly (the force is the gradient of the stored energy), so the new
    // force alone gives the energy after the break (d pairs instead of d + d(d+1)/4 + 1/2 for W as well).
    const bool with_w = sys_.constrained();
    if (with_w) sys_.op().force_and_energy(s.uc(), s.ff(), s.W.data());
    else sys_.op().force(s.uc(), s.ff());
    ++applies_;
    ++mask_updates_;
    energy_terms(s, with_w);
    s.fracture += before - s.elastic;
  }

  // body(thread, first, last) on each thread's equal share [first, last) of the runs (in parallel; empty shares skipped).
  template <class Body>
  void thread_shares(Body&& body) const {
    const std::int64_t nr = std::int64_t(runs_.size());
#pragma omp parallel num_threads(sys_.threads())
    {
      const int tid = omp_get_thread_num(), nt = omp_get_num_threads();
      const std::int64_t chunk = (nr + nt - 1) / nt, r0 = std::min(nr, tid * chunk), r1 = std::min(nr, r0 + chunk);
      if (r1 > r0) body(tid, r0, r1);
    }
  }

  // The runs [first, last) within the local index range [begin, end) (a row of the box: runs never cross rows).
  std::pair<std::int64_t, std::int64_t> runs_in(std::int64_t begin, std::int64_t end) const {
    auto r0 = std::lower_bound(runs_.begin(), runs_.end(), begin,
                               [](const std::array<std::int64_t, 2>& run, std::int64_t n) { return run[0] < n; });
    std::int64_t first = std::int64_t(r0 - runs_.begin()), last = first;
    while (last < std::int64_t(runs_.size()) && runs_[std::size_t(last)][0] < end) ++last;
    return {first, last};
  }

  // The first kick and the drift over runs [first, last): v += h/2 (f + b)/rho, u += h v (the body force read only on
  // runs where it is not 0); the body force's work over the first half of the drift into `work`.
  void drift(State& s, double h, std::int64_t first, std::int64_t last, double& work) {
    const int d = sys_.dim();
    const double rho = sys_.spec().material.rho;
    const bool body = sys_.has_body_force();
    double w = 0;
    for (std::int64_t r = first; r < last; ++r) {
      const std::int64_t b0 = runs_[std::size_t(r)][0], e0 = runs_[std::size_t(r)][1];
      const bool br = body && run_body_[std::size_t(r)];
      for (int c = 0; c < d; ++c) {
        double* v = s.v[std::size_t(c)].data();
        double* u = s.u[std::size_t(c)].data();
        const double* f = s.f[std::size_t(c)].data();
        if (br) {
          const double* bf = s.b[std::size_t(c)].data();
#pragma omp simd reduction(+ : w)
          for (std::int64_t n = b0; n < e0; ++n) {
            v[n] += 0.5 * h * (f[n] + bf[n]) / rho;
            u[n] += h * v[n];
            w += 0.5 * bf[n] * h * v[n];
          }
        } else {
#pragma omp simd
          for (std::int64_t n = b0; n < e0; ++n) {
            v[n] += 0.5 * h * f[n] / rho;
            u[n] += h * v[n];
          }
        }
      }
    }
    work += w;
  }

  // The second kick v += h/2 (f + b)/rho over runs [first, last) into `acc` (kinetic energy, the body force's work
  // over the second half of the drift); with `sums` also -1/2 u.f, |f|^2, W and, with fracture, the breaking test
  // (lambda = 0 where W >= W_c).
  void kick(State& s, double h, std::int64_t first, std::int64_t last, bool sums, KickSums& acc) {
    const int d = sys_.dim();
    const double rho = sys_.spec().material.rho;
    const bool body = sys_.has_body_force(), fracture = sys_.spec().fracture();
    const double* W = fracture || sys_.constrained() ? s.W.data() : nullptr;
    double* lam = s.lambda.data();
    const double wc = fracture ? sys_.spec().w_critical() : 0.0;
    double kin = 0, work = 0, uf = 0, ff = 0, ws = 0;
    for (std::int64_t r = first; r < last; ++r) {
      const std::int64_t b0 = runs_[std::size_t(r)][0], e0 = runs_[std::size_t(r)][1];
      const bool br = body && run_body_[std::size_t(r)];
      for (int c = 0; c < d; ++c) {
        double* v = s.v[std::size_t(c)].data();
        const double* u = s.u[std::size_t(c)].data();
        const double* f = s.f[std::size_t(c)].data();
        const double* bf = br ? s.b[std::size_t(c)].data() : nullptr;
        if (br) {
#pragma omp simd reduction(+ : kin, work)
          for (std::int64_t n = b0; n < e0; ++n) {
            const double v_half = v[n];
            const double vn = v_half + 0.5 * h * (f[n] + bf[n]) / rho;
            v[n] = vn;
            kin += 0.5 * rho * vn * vn;
            work += 0.5 * bf[n] * h * v_half;
          }
        } else {
#pragma omp simd reduction(+ : kin)
          for (std::int64_t n = b0; n < e0; ++n) {
            const double vn = v[n] + 0.5 * h * f[n] / rho;
            v[n] = vn;
            kin += 0.5 * rho * vn * vn;
          }
        }
        if (sums) {
#pragma omp simd reduction(+ : uf, ff)
          for (std::int64_t n = b0; n < e0; ++n) {
            uf -= 0.5 * u[n] * f[n];
            ff += f[n] * f[n];
          }
        }
      }
      if (sums && W) {
#pragma omp simd reduction(+ : ws)
        for (std::int64_t n = b0; n < e0; ++n) ws += W[n];
      }
      if (sums && fracture)
        for (std::int64_t n = b0; n < e0; ++n)
          if (lam[n] != 0.0 && W[n] >= wc) {
            lam[n] = 0.0;
            ++acc.broken;
          }
    }
    acc.kin += kin;
    acc.work += work;
    acc.uf += uf;
    acc.ff += ff;
    acc.ws += ws;
  }

  // The free nodes as runs [begin, end) of consecutive local indices (within one row of the box), for contiguous
  // passes; fused_: no rank has a pinned node (collective, so that every rank takes the same reductions).
  void build_runs() {
    runs_.clear();
    for (std::int64_t n : sys_.free_nodes()) {
      if (!runs_.empty() && runs_.back()[1] == n) ++runs_.back()[1];
      else runs_.push_back({n, n + 1});
    }
    fused_ = sys_.reduction().sum(std::int64_t(sys_.pinned_nodes().size())) == 0;
    per_thread_.assign(std::size_t(std::max(sys_.op().threads(), 1)), KickSums{});
  }

  // The runs on which the body force is not 0 (all of them when it depends on t): the kicks read b there only.
  void mark_body_runs(const State& s) {
    run_body_.assign(runs_.size(), 1);
    if (!sys_.has_body_force() || sys_.body_force_depends_on_time()) return;
    for (std::size_t r = 0; r < runs_.size(); ++r) {
      bool any = false;
      for (int c = 0; c < sys_.dim() && !any; ++c)
        for (std::int64_t n = runs_[r][0]; n < runs_[r][1] && !any; ++n) any = s.b[std::size_t(c)][n] != 0.0;
      run_body_[r] = any;
    }
  }

  System& sys_;
  std::vector<std::array<std::int64_t, 2>> runs_;
  std::vector<char> run_body_;       // per run: the body force is not 0 somewhere on it
  std::vector<KickSums> per_thread_;  // the kicks' partial sums, one per thread
  bool fused_ = false;
  std::int64_t applies_ = 0, steps_ = 0, mask_updates_ = 0;
  double force_norm2_ = 0, step_seconds_ = 0, step_fft_seconds_ = 0;
};

// Static: F(u) + b = 0 on the free Omega nodes, GMRES on the packed unknowns (d values per free node), one solve per
// load step (the data at t + dt); with fracture, break-and-resolve rounds at each load.
class Static final : public Stepper {
 public:
  explicit Static(System& sys) : sys_(sys) {}

  void start(State* s, double t0) override {
    sys_.set_time(t0);
    sys_.constrain(s->uf());
    sys_.op().set_mask(s->lambda.data());
  }
  void resume(State* s, double t0) override { start(s, t0); }

  void step(State* s, double& t, double& dt) override {
    const double t1 = t + dt;
    const int d = sys_.dim();
    sys_.set_time(t1);
    Operator& op = sys_.op();
    const std::int64_t np = sys_.local().padded_size();
    std::array<engine::AlignedBuffer, 3> w, z;
    for (int c = 0; c < d; ++c) {
      w[std::size_t(c)] = engine::AlignedBuffer(np);
      z[std::size_t(c)] = engine::AlignedBuffer(np);
    }
    Fields wf{w[0].data(), w[1].data(), w[2].data()}, zf{z[0].data(), z[1].data(), z[2].data()};
    if (sys_.has_body_force()) sys_.body_force({s->b[0].data(), s->b[1].data(), s->b[2].data()});
    // The unknowns: the free nodes with lambda != 0 (a broken or pre-cracked node has no bond: its u enters no force,
    // it would only add a null space; it keeps the value it had).
    std::vector<std::int64_t> nodes;
    auto pack = [&](const Fields& F, double* x) {
      for (std::size_t q = 0; q < nodes.size(); ++q)
        for (int c = 0; c < d; ++c) x[q * std::size_t(d) + std::size_t(c)] = F[std::size_t(c)][nodes[q]];
    };
    auto unpack = [&](const double* x, const Fields& F) {
      for (int c = 0; c < d; ++c) std::fill(F[std::size_t(c)], F[std::size_t(c)] + np, 0.0);
      for (std::size_t q = 0; q < nodes.size(); ++q)
        for (int c = 0; c < d; ++c) F[std::size_t(c)][nodes[q]] = x[q * std::size_t(d) + std::size_t(c)];
    };
    auto A = [&](const double* in, double* out) {  // A x = -F_hom(x)
      unpack(in, wf);
      sys_.constrain_homogeneous(wf);
      op.force({wf[0], wf[1], wf[2]}, zf);
      ++applies_;
      pack(zf, out);
      for (std::size_t k = 0; k < nodes.size() * std::size_t(d); ++k) out[k] = -out[k];
    };
    auto M = [&](const double* in, double* out) {
      unpack(in, wf);
      op.precondition({wf[0], wf[1], wf[2]}, zf);
      pack(zf, out);
    };
    // One solve for the current mask, from the current u (the previous load step's solution, or the initial u).
    auto solve = [&] {
      nodes.clear();
      for (std::int64_t q : sys_.free_nodes())
        if (s->lambda[q] != 0.0) nodes.push_back(q);
      const std::size_t n = nodes.size() * std::size_t(d);
      // rhs = F(u_data) + b with u = 0 on the free nodes and the boundary data on Gamma and the pinned nodes.
      for (int c = 0; c < d; ++c) std::fill(w[std::size_t(c)].data(), w[std::size_t(c)].data() + np, 0.0);
      sys_.constrain(wf);
      op.force({wf[0], wf[1], wf[2]}, zf);
      ++applies_;
      std::vector<double> rhs(n), x(n, 0.0);
      for (std::size_t q = 0; q < nodes.size(); ++q)
        for (int c = 0; c < d; ++c)
          rhs[q * std::size_t(d) + std::size_t(c)] =
              zf[std::size_t(c)][nodes[q]] + (sys_.has_body_force() ? s->b[std::size_t(c)][nodes[q]] : 0.0);
      pack(s->uf(), x.data());
      if (sys_.spec().time.static_method == "adr") {
        result_ = relax(rhs, x, A);
      } else {
        if (!solver_ || solver_n_ != n) {
          solver_ = std::make_unique<engine::Gmres>(n, sys_.spec().time.krylov, sys_.threads(), sys_.reduction());
          solver_n_ = n;
        }
        result_ = solver_->solve(A, M, rhs.data(), x.data());
      }
      iterations_ += result_.iterations;
      ++solves_;
      for (std::size_t q = 0; q < nodes.size(); ++q)
        for (int c = 0; c < d; ++c) s->u[std::size_t(c)][nodes[q]] = x[q * std::size_t(d) + std::size_t(c)];
      sys_.constrain(s->uf());
    };
    solve();
    // Quasi-static fracture (load stepping, PeriFast's node criterion): at the load of this step, lambda = 0 where
    // W >= W_c and the solve is repeated with the new mask until no node breaks (at most fracture.max_rounds
    // rounds). The energy released at this load, the elastic energy at equilibrium before the first break minus that
    // after the last re-solve (the boundary data held fixed: the re-equilibration releases energy too, which a
    // quasi-static model has nowhere else to put), is the dissipated energy of the ledger.
    if (sys_.spec().fracture()) {
      const double dv = sys_.local().cell_volume();
      auto elastic_energy = [&] {
        op.force_and_energy(s->uc(), s->ff(), s->W.data());
        ++applies_;
        double e = 0;
        for (std::int64_t q : sys_.domain().omega) e += s->W[q] * dv;
        return sys_.reduction().sum(e);
      };
      const double before = elastic_energy();
      bool any = false;
      for (int round = 0;; ++round) {
        if (round > 0) elastic_energy();  // W for the current u and mask
        const std::int64_t broken = sys_.reduction().sum(break_nodes(sys_, *s));
        if (broken == 0) break;
        any = true;
        s->broken_nodes += broken;
        op.set_mask(s->lambda.data());
        if (round + 1 >= sys_.spec().fracture_max_rounds) {
          ++capped_steps_;
          break;
        }
        ++rounds_;
        solve();
      }
      if (any) s->fracture += before - elastic_energy();
    }
    op.force(s->uc(), s->ff());
    ++applies_;
    const auto e = energies(sys_, *s);
    s->elastic = e[1];
    t = t1;
  }

  engine::StepperCounts counts() const override { return {0, applies_}; }
  nlohmann::json report() const override {
    const bool adr = sys_.spec().time.static_method == "adr";
    nlohmann::json j = {{"integrator", "static"},
                        {"method", adr ? "adaptive dynamic relaxation" : "gmres + Fourier preconditioner"},
                        {"iterations", iterations_}, {"solves", solves_}, {"relative_residual", result_.relative_residual},
                        {"converged", result_.converged}, {"fft_pairs", sys_.op().fft_pairs()}};
    if (sys_.spec().fracture()) {
      j["fracture_rounds"] = rounds_;  // re-solves after a break, over all load steps
      j["fracture_rounds_capped"] = capped_steps_;  // load steps that hit fracture.max_rounds with nodes still breaking
    }
    return j;
  }

 private:
  // Adaptive dynamic relaxation (Kilic & Madenci, Theor. Appl. Fract. Mech. 53, 2010) for A x = rhs with A = K (the
  // stiffness of the free bonded nodes): the pseudo-dynamics Lambda x'' + c Lambda x' = r, r = rhs - A x, central
  // differences with a unit step, v(n+1/2) = ((2 - c) v(n-1/2) + 2 r / Lambda) / (2 + c), x += v(n+1/2); the
  // fictitious mass Lambda = 0.3 lambda_max(K) of the periodic lattice (stable: Lambda >= lambda_max / 4 with the unit
  // step; a uniform mass, so the damping adapts to the lowest mode), the damping c = 2 sqrt(x.K_n x / x.x) from the
  // local stiffness estimate K_n,ii = (r_i(n-1) - r_i(n)) / (Lambda v_i(n-1/2)), clamped to [0, 1.99]. Stops when
  // ||r|| <= solver.tol max(||rhs||, ||r_0||) or after solver.max_iterations (one force evaluation each).
  template <class Apply>
  engine::KrylovResult relax(const std::vector<double>& rhs, std::vector<double>& x, Apply&& A) {
    const std::size_t n = x.size();
    const double mass = 0.3 * std::pow(sys_.op().max_frequency(1.0), 2);
    std::vector<double> Ax(n), r(n), r_old(n), v(n, 0.0);
    auto residual = [&] {
      A(x.data(), Ax.data());
      for (std::size_t k = 0; k < n; ++k) r[k] = rhs[k] - Ax[k];
    };
    auto norm = [&](const std::vector<double>& a) {
      double s2 = 0;
      for (double q : a) s2 += q * q;
      return std::sqrt(sys_.reduction().sum(s2));
    };
    const double bnorm = norm(rhs), tol = sys_.spec().time.krylov.tol;
    const int max_it = sys_.spec().time.krylov.max_iterations;
    engine::KrylovResult res;
    residual();
    double rn = norm(r);
    // The reference: ||rhs||, or the initial residual when it is larger (a warm start from a state that the new mask
    // has unloaded, e.g. pieces cut off from the loaded faces, whose rhs is near 0).
    const double ref = std::max(bnorm, rn);
    if (ref == 0.0 || rn <= tol * ref) {
      res.converged = true;
      res.relative_residual = ref > 0 ? rn / ref : 0.0;
      return res;
    }
    for (std::size_t k = 0; k < n; ++k) v[k] = 0.5 * r[k] / mass;  // the first half step (v(-1/2) = 0)
    for (int it = 1; it <= max_it; ++it) {
      for (std::size_t k = 0; k < n; ++k) x[k] += v[k];
      r_old.swap(r);
      residual();
      ++res.iterations;
      rn = norm(r);
      if (!std::isfinite(rn) || rn > 1e8 * ref) break;  // diverged (reported as not converged)
      if (rn <= tol * ref) {
        res.converged = true;
        break;
      }
      double num = 0, den = 0;
      for (std::size_t k = 0; k < n; ++k) {
        if (v[k] != 0.0) num += x[k] * x[k] * (r_old[k] - r[k]) / (mass * v[k]);
        den += x[k] * x[k];
      }
      num = sys_.reduction().sum(num);
      den = sys_.reduction().sum(den);
      const double c = den > 0 && num > 0 ? std::min(2.0 * std::sqrt(num / den), 1.99) : 0.0;
      for (std::size_t k = 0; k < n; ++k) v[k] = ((2.0 - c) * v[k] + 2.0 * r[k] / mass) / (2.0 + c);
    }
    res.relative_residual = rn / ref;
    return res;
  }

  System& sys_;
  std::int64_t applies_ = 0, iterations_ = 0, solves_ = 0, rounds_ = 0, capped_steps_ = 0;
  std::unique_ptr<engine::Gmres> solver_;
  std::size_t solver_n_ = 0;
  engine::KrylovResult result_;
};

}  // namespace

std::unique_ptr<Stepper> make_verlet_stepper(System& sys) { return std::make_unique<Verlet>(sys); }
std::unique_ptr<Stepper> make_static_stepper(System& sys) { return std::make_unique<Static>(sys); }

}  // namespace horizon::mechanics
