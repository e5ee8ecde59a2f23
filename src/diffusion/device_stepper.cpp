// The device stepper: plan building (symbol, masks, constraint maps) and the Euler/RK4, EC/VP algorithm over a DeviceEngine.
#include "horizon/diffusion/device_stepper.hpp"

#include <fmt/format.h>

#include <algorithm>

#include "horizon/core/errors.hpp"
#include "horizon/diffusion/backend.hpp"

namespace horizon::diffusion {
namespace {

std::string trimmed(const std::string& s) {
  auto b = s.find_first_not_of(" \t\r\n");
  auto e = s.find_last_not_of(" \t\r\n");
  return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}

// A factor the device can evaluate: "u" or an expression of nothing but delta, nu and constants.
bool device_factor(const Expression& e, DeviceFactor& kind, double& value, double delta, double nu) {
  if (trimmed(e.text()) == "u") {
    kind = DeviceFactor::identity;
    return true;
  }
  for (const char* v : {"x", "y", "z", "u", "t"})
    if (!e.independent_of(v)) return false;
  kind = DeviceFactor::constant;
  value = e({0, 0, 0, 0, 0, delta, nu});
  return true;
}

}  // namespace

std::string device_unsupported_reason(bool direct_operator, const std::optional<NonlinearSpec>& nl,
                                      const std::string& integrator) {
  if (direct_operator) return "discretization.operator: direct runs on the CPU only (use fft)";
  if (integrator != "euler" && integrator != "rk4")
    return fmt::format("time.integrator: {} runs on the CPU only (the device runs euler and rk4)", integrator);
  if (nl) {
    DeviceFactor k;
    double v;
    for (const Expression* e : {&nl->f, &nl->h})
      if (!device_factor(*e, k, v, 1, 1))
        return fmt::format("nonlinear factor '{}': a device evaluates only `u` or a constant (no x, y, z, t or "
                           "functions of u); use the cpu backend", e->text());
  }
  return "";
}

DevicePlan make_device_plan(const Grid& g, const Kernel& k, double nu, const Domain& d, const Constraints& c,
                            const std::optional<NonlinearSpec>& nl, bool has_source, const StepperConfig& cfg,
                            Planner planner) {
  DevicePlan p;
  p.dim = g.dim;
  p.cells = g.cells;
  p.padded_x = g.padded_x();
  p.padded_size = g.padded_size();
  p.spectral_size = g.spectral_size();
  p.nu = nu;
  p.beta = discrete_beta(g, k);
  p.fused = !nl && cfg.method == ConstraintMethod::ec && cfg.integrator == Integrator::euler;
  p.rk4 = cfg.integrator == Integrator::rk4;
  p.vp = cfg.method == ConstraintMethod::vp;
  p.source = has_source;
  p.generic_buffers = !p.fused;
  // The symbol exactly as the CPU operator / fused step compute it (FFT of the sampled kernel, real part, scaled).
  {
    AlignedBuffer b(g.padded_size());
    FftPair fft(g, b.data(), 1, planner);
    std::vector<double> mu = sample_kernel(g, k);
    for (std::int64_t n = 0; n < g.padded_size(); ++n) b[n] = mu[std::size_t(n)];
    fft.forward();
    const double scale = (p.fused ? nu * cfg.dt : 1.0) * g.cell_volume() / double(g.nodes());
    p.symbol.resize(std::size_t(g.spectral_size()));
    for (std::int64_t n = 0; n < g.spectral_size(); ++n) p.symbol[std::size_t(n)] = fft.spectrum()[n][0] * scale;
  }
  p.fused_a = 1.0 - nu * cfg.dt * p.beta;
  p.chi = omega_mask(d);
  p.omega = d.omega;
  p.gamma = c.gamma_nodes();
  p.gap = c.gap_nodes();
  p.ptr = c.term_ptr();
  p.idx = c.term_index();
  p.w = c.term_weight();
  if (nl) {
    p.nonlinear = true;
    p.same = trimmed(nl->f.text()) == trimmed(nl->h.text());
    const double delta = k.delta();
    if (!device_factor(nl->f, p.f, p.f_value, delta, nu) || !device_factor(nl->h, p.h, p.h_value, delta, nu))
      throw InputError("backend cuda: " + device_unsupported_reason(false, nl));
  }
  return p;
}

DeviceStepper::DeviceStepper(const Grid& g, const Domain& d, Constraints& c, const NodeFunction* source,
                             const StepperConfig& cfg, DevicePlan plan, std::unique_ptr<DeviceEngine> engine)
    : g_(g), d_(d), c_(c), src_(source), cfg_(cfg), plan_(std::move(plan)), engine_(std::move(engine)) {}

void DeviceStepper::constraints_at(double t) {
  c_.set_time(t);
  if (!offsets_ready_ || c_.depends_on_time()) {
    engine_->set_offsets(c_.offsets().data());
    offsets_ready_ = true;
  }
}

void DeviceStepper::initialize(double* u, double t0) {
  constraints_at(t0);
  c_.apply(u);  // on the host, as the CPU steppers do; then the constrained state goes up once
  resume(u);
}

void DeviceStepper::resume(double* u) {
  engine_->upload(Slot::u, u);
  if (plan_.fused) engine_->copy(Slot::work, Slot::u);
}

void DeviceStepper::download(double* u) { engine_->download(Slot::u, u); }

double DeviceStepper::max_abs_error(const double* exact) {
  packed_.resize(d_.omega.size());
  for (std::size_t q = 0; q < d_.omega.size(); ++q) packed_[q] = exact[d_.omega[q]];
  return engine_->max_abs_diff_omega(Slot::u, packed_.data());
}

double DeviceStepper::omega_mean() { return engine_->sum_omega(Slot::u) / double(d_.omega.size()); }

std::vector<double> DeviceStepper::gather(const std::vector<std::int64_t>& nodes) {
  std::vector<double> out(nodes.size());
  if (!nodes.empty()) engine_->gather(Slot::u, nodes, out.data());
  return out;
}

// Source r(t) on Omega into slot r (scaled by dt in the fused step, as the CPU fused step does).
void DeviceStepper::rhs(Slot U, double t, Slot K) {
  engine_->apply_operator(U, K);
  if (src_) {
    if (src_->depends_on_time() || !r_ready_) {
      host_.resize(std::size_t(g_.padded_size()));
      src_->evaluate_at(d_.omega, nullptr, t, host_.data());
      packed_.resize(d_.omega.size());
      for (std::size_t q = 0; q < d_.omega.size(); ++q) packed_[q] = host_[std::size_t(d_.omega[q])];
      engine_->set_omega(Slot::r, packed_.data(), 1.0);
      r_ready_ = true;
    }
    engine_->add_on_omega(K, Slot::r);
  }
  if (cfg_.method == ConstraintMethod::vp) {
    engine_->copy(Slot::w, U);
    constraints_at(t);
    engine_->constrain(Slot::w, false);
    engine_->penalize(K, U, Slot::w, 1.0 / cfg_.penalty);
  }
}

void DeviceStepper::step(double*, std::int64_t n) {
  const double dt = cfg_.dt, t = double(n) * dt;
  if (plan_.fused) {
    if (src_ && (src_->depends_on_time() || !r_ready_)) {
      host_.resize(std::size_t(g_.padded_size()));
      src_->evaluate_at(d_.omega, nullptr, t, host_.data());
      packed_.resize(d_.omega.size());
      // The CPU fused step multiplies r by dt in place (r[m] *= dt): same product here.
      for (std::size_t q = 0; q < d_.omega.size(); ++q) packed_[q] = host_[std::size_t(d_.omega[q])] * dt;
      engine_->set_omega(Slot::r, packed_.data(), 1.0);
      r_ready_ = true;
    }
    engine_->fused_euler();
    constraints_at(t + dt);
    engine_->constrain(Slot::u, true);
    return;
  }
  const bool ec = cfg_.method == ConstraintMethod::ec;
  if (cfg_.integrator == Integrator::euler) {
    rhs(Slot::u, t, Slot::k);
    engine_->update(Slot::u, Slot::u, Slot::k, dt, ec);
    if (ec) {
      constraints_at(t + dt);
      engine_->constrain(Slot::u, false);
    }
    return;
  }
  // Classical RK4, exactly the CPU GenericStepper's sequence.
  rhs(Slot::u, t, Slot::k);
  engine_->copy(Slot::stage, Slot::u);
  engine_->accumulate(Slot::acc, Slot::k, 1.0, true, ec);
  engine_->update(Slot::stage, Slot::u, Slot::k, 0.5 * dt, ec);
  if (ec) { constraints_at(t + 0.5 * dt); engine_->constrain(Slot::stage, false); }
  rhs(Slot::stage, t + 0.5 * dt, Slot::k);
  engine_->accumulate(Slot::acc, Slot::k, 2.0, false, ec);
  engine_->update(Slot::stage, Slot::u, Slot::k, 0.5 * dt, ec);
  if (ec) engine_->constrain(Slot::stage, false);
  rhs(Slot::stage, t + 0.5 * dt, Slot::k);
  engine_->accumulate(Slot::acc, Slot::k, 2.0, false, ec);
  engine_->update(Slot::stage, Slot::u, Slot::k, dt, ec);
  if (ec) { constraints_at(t + dt); engine_->constrain(Slot::stage, false); }
  rhs(Slot::stage, t + dt, Slot::k);
  engine_->accumulate(Slot::acc, Slot::k, 1.0, false, ec);
  engine_->update(Slot::u, Slot::u, Slot::acc, dt / 6.0, ec);
  if (ec) { constraints_at(t + dt); engine_->constrain(Slot::u, false); }
}

std::unique_ptr<DeviceStepper> make_device_stepper(const std::string& kind, const Grid& g, const Kernel& k, double nu,
                                                   const Domain& d, Constraints& c, const NodeFunction* source,
                                                   const std::optional<NonlinearSpec>& nonlinear,
                                                   const StepperConfig& cfg) {
  DevicePlan plan = make_device_plan(g, k, nu, d, c, nonlinear, source != nullptr, cfg);
  std::unique_ptr<DeviceEngine> engine;
  if (kind == "host") {
    engine = make_host_engine(plan);
  } else if (kind == "cuda") {
    if (!backend_compiled(Backend::cuda)) throw InputError(backend_unavailable_reason(Backend::cuda));
    engine = make_cuda_engine(plan);
  } else {
    throw std::logic_error("make_device_stepper: unknown engine kind " + kind);
  }
  return std::make_unique<DeviceStepper>(g, d, c, source, cfg, std::move(plan), std::move(engine));
}

}  // namespace horizon::diffusion
