// The integrator table (one row per method: kind, stability, capabilities, backends, work vectors, factory) and make_stepper.
#include <algorithm>
#include <stdexcept>

#include "horizon/diffusion/bdf2.hpp"
#include "horizon/diffusion/explicit_stepper.hpp"
#include "horizon/diffusion/exponential.hpp"
#include "horizon/diffusion/implicit.hpp"
#include "horizon/diffusion/rkl2.hpp"
#include "horizon/diffusion/steady.hpp"
#include "horizon/diffusion/stepper.hpp"
#include "horizon/diffusion/system.hpp"

namespace horizon::diffusion {

using engine::Backend;

namespace {

// Euler and RK4: the fused FFT variant when the configuration has one on this backend, else the explicit stepper over
// the backend's field engine.
std::unique_ptr<Stepper> make_explicit(DiffusionSystem& sys, const IntegratorConfig& cfg) {
  const bool vp = cfg.method == ConstraintMethod::vp, rk4 = cfg.integrator == "rk4";
  if (sys.spec().backend == Backend::cuda)
    return make_explicit_stepper(sys, cfg, make_cuda_field_engine(sys, rk4, vp, cfg.dt));
  if (cfg.fused)
    if (auto st = make_fused_stepper(sys, cfg)) return st;
  sys.op();  // the operator's plans before the stepper's buffers
  return make_explicit_stepper(sys, cfg, make_host_engine(sys, rk4, vp));
}

template <std::unique_ptr<Stepper> (*F)(DiffusionSystem&, const IntegratorConfig&)>
std::unique_ptr<Stepper> with_operator(DiffusionSystem& sys, const IntegratorConfig& cfg) {
  sys.op();  // the operator's plans first, then the stepper's (preconditioner) plans
  // precision float: adaptive bdf2 starts in double (its plans now), except on a lifted field (time.lift: box), whose
  // start runs in float (Bdf2Stepper): no double plans, which cost as long to measure as the float ones
  if (cfg.adaptive && !cfg.lift) sys.double_op();
  return F(sys, cfg);
}

}  // namespace

const std::vector<IntegratorInfo>& integrator_table() {
  using K = IntegratorKind;
  const std::vector<Backend> all{Backend::cpu, Backend::mpi, Backend::cuda}, host{Backend::cpu, Backend::mpi};
  // name, kind, stability, adaptive, nonlinear, vp, float, backends, fused, padded, omega, omega adaptive, doc, make
  static const std::vector<IntegratorInfo> table{
      {"euler", K::explicit_rk, 2.0, false, true, true, true, all,
       "linear fft operator: in-place transform of u with the dt-scaled symbol (cpu, mpi; float on cpu); cuda: one fused "
       "kernel (ec, no source)",
       2, 0, 0, "forward Euler, the paper's scheme (order 1; dt <= 2 / rate)", make_explicit},
      {"rk4", K::explicit_rk, 2.785, false, true, true, true, all,
       "linear fft operator: one fused pass per stage (cpu, mpi; float with ec on cpu)", 4, 0, 0,
       "classical Runge-Kutta (order 4; dt <= 2.785 / rate)", make_explicit},
      {"rkl2", K::stabilized, 0.0, true, true, false, false, host, "", 0, 5, 6,
       "Runge-Kutta-Legendre super-time-stepping (order 2; s stages per step with s^2 ~ 2 rate dt; no solves)",
       with_operator<make_rkl2_stepper>},
      {"cn", K::implicit, 0.0, false, false, false, false, host, "", 0, 5, 5,
       "Crank-Nicolson with a Rannacher start (order 2; GMRES with the periodic FFT preconditioner)",
       with_operator<make_crank_nicolson_stepper>},
      {"bdf2", K::implicit, 0.0, true, false, false, false, host, "", 0, 7, 11,
       "variable-step BDF2 (order 2, L-stable; adaptive with an explicit RKL2 start)", with_operator<make_bdf2_stepper>},
      {"backward_euler", K::implicit, 0.0, false, false, false, false, host, "", 0, 5, 5,
       "backward Euler (order 1, L-stable)", with_operator<make_backward_euler_stepper>},
      {"exponential", K::implicit, 0.0, false, false, false, false, host, "", 0, 13, 13,
       "exact in time for time-independent data: exp(dt J) by a CF rational approximation (time.rational_degree n, "
       "error ~9.3^-n; n/2 complex GMRES solves per step)",
       with_operator<make_exponential_stepper>},
      {"steady", K::steady, 0.0, false, false, false, false, host, "", 0, 4, 4,
       "the steady state nu L u + r = 0 by one preconditioned GMRES solve (time.mode: steady)",
       with_operator<make_steady_stepper>},
  };
  return table;
}

const IntegratorInfo& integrator_info(const std::string& name) {
  for (const auto& r : integrator_table())
    if (r.name == name) return r;
  throw std::out_of_range("no integrator '" + name + "'");
}

std::vector<std::string> integrator_names() {
  std::vector<std::string> v;
  for (const auto& r : integrator_table())
    if (r.kind != IntegratorKind::steady) v.push_back(r.name);
  return v;
}

std::unique_ptr<Stepper> make_stepper(DiffusionSystem& sys, const IntegratorConfig& cfg) {
  return integrator_info(cfg.integrator).make(sys, cfg);
}

IntegratorConfig integrator_config(const DiffusionSpec& s) {
  IntegratorConfig c;
  c.integrator = s.time.integrator;
  c.dt = s.time.dt;
  c.rate = s.time.rate;
  c.safety = s.time.safety;
  c.stages = s.time.stages;
  c.rational_degree = s.time.rational_degree;
  c.adaptive = s.time.adaptive;
  c.rtol = s.time.rtol;
  c.atol = s.time.atol;
  c.rms = s.time.error_norm == "rms";
  c.dt_initial = s.time.dt_initial;
  c.krylov = s.time.krylov;
  c.method = s.method;
  c.penalty = s.penalty;
  c.precision = s.precision;
  c.fused = s.fused();
  c.lift = s.time.lift == "box";
  return c;
}

std::vector<double> Stepper::gather(double* u, double t, const std::vector<std::int64_t>& nodes) {
  sync(u, t);
  std::vector<double> v;
  v.reserve(nodes.size());
  for (std::int64_t n : nodes) v.push_back(u[n]);
  return v;
}

double stiffness_rate(const Grid& g, const Kernel& k, double nu, double nonlinear_factor, ConstraintMethod m,
                      double penalty) {
  std::vector<double> sym = kernel_symbol(g, k);
  double mn = *std::min_element(sym.begin(), sym.end());
  double rate = nu * nonlinear_factor * (discrete_beta(g, k) - mn);
  if (m == ConstraintMethod::vp) rate += 1.0 / penalty;
  return rate;
}

}  // namespace horizon::diffusion
