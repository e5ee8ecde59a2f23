// Builds the diffusion system on a decomposition: domain, constraint maps with their halo exchange, source, operator.
#include "horizon/diffusion/system.hpp"

#include <algorithm>
#include <cmath>

#include "horizon/core/errors.hpp"

namespace horizon::diffusion {

DiffusionSystem::DiffusionSystem(const DiffusionSpec& spec, std::unique_ptr<engine::Decomposition> decomposition,
                                 int threads)
    : spec_(spec), decomp_(std::move(decomposition)), threads_(threads) {
  const Grid& g = local();
  if (spec.geometry) {  // a shape-defined Omega: classified and mapped by read_spec (serial)
    if (decomp_->name() != "serial") throw RuntimeError("a shape-defined Omega needs the serial decomposition");
    domain_ = spec.geometry->take_domain(g, spec.delta, threads);
  } else {
    domain_ = decomp_->classify(spec.domain, spec.delta, threads);
  }
  omega_count_ = reduction().sum(std::int64_t(domain_.omega.size()));
  if (omega_count_ == 0) throw RuntimeError("Omega holds no node: refine discretization.cells");
  if (spec.geometry)
    constraints_ = spec.geometry->take_constraints(g, domain_, spec.delta, spec.nu, threads);
  else
    constraints_ = std::make_unique<Constraints>(g, spec.domain, domain_, spec.boundary, spec.delta, spec.nu, threads);
  exchange_ = decomp_->exchange(constraints_->read_nodes());  // the Omega nodes the Gamma maps read (MPI: halo)
  if (spec.source) source_.emplace(*spec.source, g, spec.delta, spec.nu, threads);
  beta_ = discrete_beta(global(), spec.kernel);
}

DiffusionSystem::DiffusionSystem(const DiffusionSpec& spec, std::unique_ptr<engine::Decomposition> decomposition,
                                 int threads, Domain domain, std::unique_ptr<Constraints> constraints)
    : spec_(spec), decomp_(std::move(decomposition)), threads_(threads), domain_(std::move(domain)),
      constraints_(std::move(constraints)) {
  if (decomp_->name() != "serial") throw RuntimeError("a domain built outside the system needs the serial decomposition");
  omega_count_ = std::int64_t(domain_.omega.size());
  if (omega_count_ == 0) throw RuntimeError("Omega holds no node: refine discretization.cells");
  if (spec.source) source_.emplace(*spec.source, local(), spec.delta, spec.nu, threads);
  beta_ = discrete_beta(global(), spec.kernel);
}

void DiffusionSystem::constrain(double* u, double* also) {
  if (exchange_) exchange_->exchange(u);
  constraints_->apply(u, also);
}

void DiffusionSystem::constrain(float* u) {
  if (exchange_) throw RuntimeError("float constraints are serial only");
  constraints_->apply(u);
}

void DiffusionSystem::constrain_homogeneous(double* u) {
  if (exchange_) exchange_->exchange(u);
  constraints_->apply_homogeneous(u);
}

void DiffusionSystem::constrain_homogeneous(float* u) {
  if (exchange_) throw RuntimeError("float constraints are serial only");
  constraints_->apply_homogeneous(u);
}

void DiffusionSystem::sample(double* mu) const { sample_kernel_local(global(), owned(), spec_.kernel, mu); }

std::unique_ptr<Convolution> DiffusionSystem::convolution(bool lean) const {
  return decomp_->convolution(threads_, spec_.planner, lean);
}

std::vector<double> DiffusionSystem::symbol(Convolution& conv) const {
  std::vector<double> s = conv.transform_real([&](double* mu) { sample(mu); });
  const double dv = global().cell_volume();
  for (double& v : s) v *= dv;
  return s;
}

std::vector<double> DiffusionSystem::symbol() const {
  if (decomp_->reduction().size() == 1 && decomp_->name() == "serial") return kernel_symbol(global(), spec_.kernel);
  auto conv = decomp_->convolution(1, Planner::estimate, false);
  return symbol(*conv);
}

Operator& DiffusionSystem::op() {
  if (!op_) {
    const DiffusionSpec& s = spec_;
    if (s.direct) {
      if (decomp_->name() != "serial") throw RuntimeError("the direct operator is serial only");
      op_ = make_direct_operator(global(), s.kernel, s.nu, s.nonlinear, threads_);
    } else if (float_transforms()) {
      op_ = make_float_fft_operator(global(), s.kernel, s.nu, threads_, s.planner);
    } else if (decomp_->name() == "serial") {
      op_ = make_fft_operator(global(), s.kernel, s.nu, s.nonlinear, threads_, s.planner);
    } else {
      auto conv = convolution();  // plan before any array is filled
      const std::vector<double> sym = symbol(*conv);
      op_ = make_fft_operator(owned(), std::move(conv), sym, beta_, s.delta, s.nu, s.nonlinear, threads_);
    }
  }
  return *op_;
}

void DiffusionSystem::apply_with(Operator& o, const double* U, double* LU, double t) {
  const std::int64_t off = offset();
  o.apply(U + off, LU + off, t);
  ++applies_;
}

void DiffusionSystem::apply(const double* U, double* LU, double t) { apply_with(op(), U, LU, t); }

void DiffusionSystem::apply(float* U, double) {
  auto* f = float_transforms() ? dynamic_cast<FloatFieldOperator*>(&op()) : nullptr;
  if (!f) throw RuntimeError("a float field needs precision: float on the serial linear FFT operator");
  f->apply_in_place(U + offset());
  ++applies_;
}

Operator& DiffusionSystem::double_op() {
  Operator& o = op();
  if (!float_transforms()) return o;
  if (!double_op_) double_op_ = make_fft_operator(global(), spec_.kernel, spec_.nu, std::nullopt, threads_, spec_.planner);
  return *double_op_;
}

void DiffusionSystem::apply_double(const double* U, double* LU, double t) {
  apply_with(double_op(), U, LU, t);
  ++double_applies_;
}

nlohmann::json DiffusionSystem::step_cost() const {
  nlohmann::json h = exchange_ ? exchange_->report() : nlohmann::json::object();
  std::int64_t v[2] = {h.value("halo_values_received", std::int64_t(0)), h.value("halo_exchanges", std::int64_t(0))};
  reduction().sum(v, 2);
  const std::int64_t ranks = std::max(1, reduction().size());
  return {{"halo_values_per_exchange", v[0]},  // values received per exchange, summed over the ranks
          {"halo_exchanges", v[1] / ranks},
          {"halo_seconds_max", reduction().max(h.value("halo_seconds", 0.0))},
          {"operator_applies", applies_},
          {"operator_applies_double", float_transforms() ? double_applies_ : applies_}};
}

std::unique_ptr<engine::Decomposition> make_decomposition(const DiffusionSpec& spec) {
  if (spec.backend != engine::Backend::mpi) return engine::make_serial_decomposition(spec.grid);
  return engine::make_slab_decomposition(spec.grid, mirror_reach_planes(spec.grid, spec.domain, spec.boundary, spec.delta));
}

}  // namespace horizon::diffusion
