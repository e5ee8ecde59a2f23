// The discretised diffusion problem on one decomposition (serial or MPI slabs): grids, domain, constraints, operator, source.
#pragma once
#include "horizon/diffusion/common.hpp"

#include <memory>
#include <optional>
#include <vector>

#include "horizon/diffusion/operator.hpp"
#include "horizon/diffusion/spec.hpp"
#include "horizon/engine/constraints.hpp"
#include "horizon/engine/decomposition.hpp"
#include "horizon/engine/domain.hpp"
#include "horizon/engine/node_function.hpp"

namespace horizon::diffusion {

/// Everything a stepper acts on, built once from a validated spec on a decomposition (FINUFFT-style: made here, then
/// executed many times by the stepper). Field arrays are padded arrays of local() (owned planes plus halo planes with
/// MPI); node lists in domain() hold this process's nodes as local() indices.
class DiffusionSystem {
 public:
  /// Builds the domain (FFT dilation), the constraint maps and their halo exchange, and the source; the operator and
  /// extra convolutions are made on first use (the fused FFT steps need neither). `threads` > 0. A spec with
  /// `geometry` (a shape-defined Omega, serial only) takes its classified domain and maps instead.
  DiffusionSystem(const DiffusionSpec& spec, std::unique_ptr<engine::Decomposition> decomposition, int threads);
  /// The same with the domain and the constraint maps built by the caller (geometry::classify and
  /// geometry::make_constraints for curved boundaries; serial decompositions only).
  DiffusionSystem(const DiffusionSpec& spec, std::unique_ptr<engine::Decomposition> decomposition, int threads,
                  Domain domain, std::unique_ptr<Constraints> constraints);

  const DiffusionSpec& spec() const { return spec_; }
  const engine::Decomposition& decomposition() const { return *decomp_; }
  const Grid& global() const { return decomp_->global(); }
  const Grid& local() const { return decomp_->local(); }
  const Grid& owned() const { return decomp_->owned(); }
  std::int64_t offset() const { return decomp_->offset(); }
  const Domain& domain() const { return domain_; }
  Constraints& constraints() { return *constraints_; }
  const engine::Reduction& reduction() const { return decomp_->reduction(); }
  int threads() const { return threads_; }
  double nu() const { return spec_.nu; }
  const Kernel& kernel() const { return spec_.kernel; }
  /// beta^N of the whole grid (eq. 31).
  double beta() const { return beta_; }
  /// Omega nodes over all processes.
  std::int64_t omega_count() const { return omega_count_; }
  const NodeFunction* source() const { return source_ ? &*source_ : nullptr; }

  /// The constraint pass on a local field: the halo exchange of the mirror values (MPI), then Gamma = c(t) + W u and
  /// Lambda = 0 with the data of the last constraints().set_time(); into `also` as well when not null.
  void constrain(double* u, double* also = nullptr);
  /// The same on a float field (serial only: the float fused steps).
  void constrain(float* u);
  /// The homogeneous constraint map E_0 on a local field: the halo exchange (MPI), then Gamma = W u (no data) and
  /// Lambda = 0. Float: serial only.
  void constrain_homogeneous(double* u);
  void constrain_homogeneous(float* u);
  /// nu L U on local fields (eq. 30 / 34; the operator acts on the owned planes, LU's other entries untouched).
  void apply(const double* U, double* LU, double t);
  /// nu L U in place on a float field (float_transforms() only: the EC system's float field; padding undefined).
  void apply(float* U, double t);
  /// The same with double transforms whatever the precision (`precision: float`: the evaluations that feed error
  /// estimates and the cached forcing of the EC system).
  void apply_double(const double* U, double* LU, double t);
  /// The run's operator: double, or with `precision: float` (serial, linear) the float-transform operator.
  Operator& op();
  /// The double operator (op() itself unless float_transforms(); a second operator with its own plans then).
  Operator& double_op();
  /// The linear FFT operator on the serial decomposition (the EC system then transforms its field in place).
  bool serial_linear_fft() const { return decomp_->name() == "serial" && !spec_.direct && !spec_.nonlinear; }
  /// `precision: float` on a serial linear FFT operator: op() and the periodic preconditioner transform in float.
  bool float_transforms() const { return spec_.precision == Precision::f32 && serial_linear_fft(); }
  /// A new convolution of this decomposition (plans made now).
  std::unique_ptr<Convolution> convolution(bool lean = false) const;
  /// dV Re DFT(mu^N) in `conv`'s multiplier order, transformed with conv's own plans.
  std::vector<double> symbol(Convolution& conv) const;
  /// The same with a separate estimate plan (serial: kernel_symbol(); the symbol the operator and preconditioner use).
  std::vector<double> symbol() const;
  /// Operator applies so far (apply() and apply_double()).
  std::int64_t applies() const { return applies_; }
  /// Of those, the applies with double transforms in a `precision: float` run (apply_double()).
  std::int64_t double_applies() const { return double_applies_; }
  /// summary.json `step_cost`: the halo exchange's traffic (collective: sums over the ranks) and the time in transforms.
  nlohmann::json step_cost() const;

 private:
  void sample(double* owned_padded) const;
  void apply_with(Operator& o, const double* U, double* LU, double t);

  const DiffusionSpec& spec_;
  std::unique_ptr<engine::Decomposition> decomp_;
  int threads_;
  Domain domain_;
  std::unique_ptr<Constraints> constraints_;
  std::unique_ptr<engine::Exchange> exchange_;
  std::optional<NodeFunction> source_;
  std::unique_ptr<Operator> op_, double_op_;
  double beta_ = 0;
  std::int64_t omega_count_ = 0, applies_ = 0, double_applies_ = 0;
};

/// The decomposition a spec runs on: serial for cpu/cuda, slabs for mpi (with the halo its constraint maps reach).
std::unique_ptr<engine::Decomposition> make_decomposition(const DiffusionSpec& spec);

}  // namespace horizon::diffusion
