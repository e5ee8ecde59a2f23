// The device field engine: the host side of the CUDA backend (plan building, boundary data and source uploads) over the device kernels.
#include <fmt/format.h>

#include <algorithm>

#include "horizon/core/errors.hpp"
#include "horizon/core/text.hpp"
#include "horizon/diffusion/device_plan.hpp"
#include "horizon/diffusion/field_engine.hpp"
#include "horizon/diffusion/system.hpp"
#include "horizon/engine/backend.hpp"

namespace horizon::diffusion {
namespace {

// A factor the device can evaluate: "u" or an expression of nothing but delta, nu and constants.
bool device_factor(const Expression& e, DeviceFactor& kind, double& value, double delta, double nu) {
  if (text::squeezed(e.text()) == "u") {
    kind = DeviceFactor::identity;
    return true;
  }
  for (const char* v : {"x", "y", "z", "u", "t"})
    if (!e.independent_of(v)) return false;
  kind = DeviceFactor::constant;
  value = e({0, 0, 0, 0, 0, delta, nu});
  return true;
}

DeviceSlot device_slot(Slot s) {
  switch (s) {
    case Slot::u: return DeviceSlot::u;
    case Slot::k: return DeviceSlot::k;
    case Slot::stage: return DeviceSlot::stage;
    case Slot::acc: return DeviceSlot::acc;
    case Slot::w: return DeviceSlot::w;
    case Slot::r: return DeviceSlot::r;
  }
  return DeviceSlot::u;
}

}  // namespace

std::size_t DevicePlan::field_bytes() const {
  std::size_t fields = 2 + 1;  // u, work, chi
  if (generic_buffers) fields += 1 + (rk4 ? 2 : 0) + (vp ? 1 : 0);
  if (source) fields += 1;
  if (nonlinear) fields += same ? 4 : 7;  // fa, (ha,) t1, c1, c2 (, c3, c4)
  std::size_t bytes = fields * std::size_t(padded_size) * sizeof(double);
  bytes += symbol.size() * sizeof(double);
  bytes += (omega.size() + gamma.size() + gap.size() + ptr.size() + idx.size()) * sizeof(std::int64_t);
  bytes += (w.size() + gamma.size()) * sizeof(double);
  return bytes;
}

std::string device_unsupported_reason(bool direct_operator, const std::optional<NonlinearSpec>& nl,
                                      const std::string& integrator) {
  if (direct_operator) return "discretization.operator: direct runs on the CPU only (use fft)";
  if (integrator != "euler" && integrator != "rk4")
    return fmt::format("time.integrator: {} runs on the cpu and mpi backends (the device runs euler and rk4)", integrator);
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

DevicePlan make_device_plan(DiffusionSystem& sys, bool rk4, bool vp, double dt) {
  const DiffusionSpec& s = sys.spec();
  const Grid& g = sys.global();
  const Domain& d = sys.domain();
  const Constraints& c = sys.constraints();
  DevicePlan p;
  p.dim = g.dim;
  p.cells = g.cells;
  p.padded_x = g.padded_x();
  p.padded_size = g.padded_size();
  p.spectral_size = g.spectral_size();
  p.nu = s.nu;
  p.beta = sys.beta();
  p.fused = !s.nonlinear && !vp && !rk4 && !s.source;
  p.rk4 = rk4;
  p.vp = vp;
  p.source = s.source.has_value();
  p.generic_buffers = !p.fused;
  // The symbol exactly as the CPU operator computes it (FFT of the sampled kernel, real part), scaled: dV/N, and by
  // nu dt for the fused step.
  const std::vector<double> sym = kernel_symbol(g, s.kernel);  // dV Re DFT(mu)
  const double scale = (p.fused ? s.nu * dt : 1.0) / double(g.nodes());
  p.symbol.resize(sym.size());
  for (std::size_t n = 0; n < sym.size(); ++n) p.symbol[n] = sym[n] * scale;
  p.fused_a = 1.0 - s.nu * dt * p.beta;
  p.chi = omega_mask(d);
  p.omega = d.omega;
  p.gamma = c.gamma_nodes();
  p.gap = c.gap_nodes();
  auto flat = c.flat_maps();
  p.ptr = std::move(flat.ptr);
  p.idx = std::move(flat.idx);
  p.w = std::move(flat.w);
  if (s.nonlinear) {
    p.nonlinear = true;
    p.same = text::same_expression(s.nonlinear->f.text(), s.nonlinear->h.text());
    if (!device_factor(s.nonlinear->f, p.f, p.f_value, s.delta, s.nu) ||
        !device_factor(s.nonlinear->h, p.h, p.h_value, s.delta, s.nu))
      throw InputError("backend cuda: " + device_unsupported_reason(false, s.nonlinear));
  }
  return p;
}

namespace {

class DeviceFieldEngine final : public FieldEngine {
 public:
  DeviceFieldEngine(DiffusionSystem& sys, DevicePlan plan, double dt, std::unique_ptr<DeviceEngine> e)
      : sys_(sys), p_(std::move(plan)), dt_(dt), e_(std::move(e)) {}

  void load(double* u) override {
    e_->upload(DeviceSlot::u, u);
    if (p_.fused) e_->copy(DeviceSlot::work, DeviceSlot::u);
  }
  void store(double* u) override { e_->download(DeviceSlot::u, u); }
  void copy(Slot dst, Slot src) override { e_->copy(device_slot(dst), device_slot(src)); }
  void set_time(double t) override {
    Constraints& c = sys_.constraints();
    c.set_time(t);
    if (!offsets_ready_ || c.depends_on_time()) {
      e_->set_offsets(c.offsets().data());
      offsets_ready_ = true;
    }
  }
  void constrain(Slot s) override { e_->constrain(device_slot(s), s == Slot::u && p_.fused); }
  void source(double t, double scale) override {
    const Domain& d = sys_.domain();
    host_.resize(std::size_t(sys_.local().padded_size()));
    sys_.source()->evaluate_at(d.omega, nullptr, t, host_.data());
    packed_.resize(d.omega.size());
    for (std::size_t q = 0; q < d.omega.size(); ++q) packed_[q] = host_[std::size_t(d.omega[q])];
    e_->set_omega(DeviceSlot::r, packed_.data(), scale);
  }
  void apply_operator(Slot in, Slot out, double) override { e_->apply_operator(device_slot(in), device_slot(out)); }
  void update(Slot out, Slot base, Slot k, double h, bool omega_only) override {
    e_->update(device_slot(out), device_slot(base), device_slot(k), h, omega_only);
  }
  void accumulate(Slot acc, Slot k, double s, bool first, bool omega_only) override {
    e_->accumulate(device_slot(acc), device_slot(k), s, first, omega_only);
  }
  void add_on_omega(Slot k, Slot r) override { e_->add_on_omega(device_slot(k), device_slot(r)); }
  void penalize(Slot k, Slot u, Slot w, double ie) override {
    e_->penalize(device_slot(k), device_slot(u), device_slot(w), ie);
  }
  bool fused_euler(double dt) override {
    if (!p_.fused) return false;
    e_->fused_euler(dt == dt_ ? 1.0 : dt / dt_, dt == dt_ ? p_.fused_a : 1.0 - p_.nu * dt * p_.beta);
    return true;
  }
  std::vector<double> gather(const std::vector<std::int64_t>& nodes) override {
    std::vector<double> out(nodes.size());
    if (!nodes.empty()) e_->gather(DeviceSlot::u, nodes, out.data());
    return out;
  }
  std::string description() const override { return e_->description(); }

 private:
  DiffusionSystem& sys_;
  DevicePlan p_;
  double dt_;
  std::unique_ptr<DeviceEngine> e_;
  std::vector<double> host_, packed_;
  bool offsets_ready_ = false;
};

}  // namespace

std::unique_ptr<FieldEngine> make_cuda_field_engine(DiffusionSystem& sys, bool rk4, bool vp, double dt) {
  const DiffusionSpec& s = sys.spec();
  if (auto why = device_unsupported_reason(s.direct, s.nonlinear, s.time.integrator); !why.empty())
    throw InputError("backend cuda: " + why);
  if (!engine::backend_compiled(engine::Backend::cuda))
    throw InputError(engine::backend_unavailable_reason(engine::Backend::cuda));
  DevicePlan plan = make_device_plan(sys, rk4, vp, dt);
  auto e = make_cuda_engine(plan);
  return std::make_unique<DeviceFieldEngine>(sys, std::move(plan), dt, std::move(e));
}

}  // namespace horizon::diffusion
