// The stepper of the device backends: the CPU stepper's algorithm driven through a DeviceEngine, fields kept on the device.
#pragma once
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "horizon/diffusion/constraints.hpp"
#include "horizon/diffusion/device_engine.hpp"
#include "horizon/diffusion/domain.hpp"
#include "horizon/diffusion/fft.hpp"
#include "horizon/diffusion/kernel.hpp"
#include "horizon/diffusion/node_function.hpp"
#include "horizon/diffusion/operator.hpp"
#include "horizon/diffusion/stepper.hpp"

namespace horizon::diffusion {

/// Empty when a device engine can run this configuration, else why not (the direct operator, nonlinear
/// factors other than `u` or a constant, integrators other than euler and rk4).
std::string device_unsupported_reason(bool direct_operator, const std::optional<NonlinearSpec>& nonlinear,
                                      const std::string& integrator = "euler");

/// Builds the plan: kernel symbol (FFTW on the host, once), mask, Omega list, the constraint maps of `c`.
DevicePlan make_device_plan(const Grid& g, const Kernel& k, double nu, const Domain& d, const Constraints& c,
                            const std::optional<NonlinearSpec>& nonlinear, bool has_source, const StepperConfig& cfg,
                            Planner planner = Planner::estimate);

/// A Stepper whose state lives in the engine. step(u, n) advances the DEVICE state and leaves `u` alone;
/// download(u) brings it back (the run does so only for outputs, checkpoints and the end). Host work per
/// step: Constraints::set_time and a |Gamma| upload when the boundary data depend on t, and the source on
/// Omega (host parser, |Omega| upload) when it depends on t; both as in the CPU stepper.
class DeviceStepper final : public Stepper {
 public:
  DeviceStepper(const Grid& g, const Domain& d, Constraints& c, const NodeFunction* source, const StepperConfig& cfg,
                DevicePlan plan, std::unique_ptr<DeviceEngine> engine);
  void initialize(double* u, double t0) override;  ///< constrains u on the host, uploads it
  void step(double* u, std::int64_t n) override;   ///< device state only; u untouched
  void resume(double* u) override;                 ///< uploads u
  void download(double* u);
  bool owns_state() const override { return true; }
  void sync(double* u) override { download(u); }
  std::vector<double> gather(const double* u, const std::vector<std::int64_t>& nodes) override {
    (void)u;
    return gather(nodes);
  }
  /// max over Omega of |u - exact| (exact: padded host array, read at the Omega nodes).
  double max_abs_error(const double* exact);
  double omega_mean();
  std::vector<double> gather(const std::vector<std::int64_t>& nodes);
  DeviceEngine& engine() { return *engine_; }
  const DevicePlan& plan() const { return plan_; }

 private:
  void constraints_at(double t);
  void rhs(Slot U, double t, Slot K);
  const Grid& g_;
  const Domain& d_;
  Constraints& c_;
  const NodeFunction* src_;
  StepperConfig cfg_;
  DevicePlan plan_;
  std::unique_ptr<DeviceEngine> engine_;
  std::vector<double> host_, packed_;
  bool offsets_ready_ = false, r_ready_ = false;
};

/// The plan and the engine in one call: kind "cuda" (needs a device) or "host" (the reference engine).
std::unique_ptr<DeviceStepper> make_device_stepper(const std::string& kind, const Grid& g, const Kernel& k, double nu,
                                                   const Domain& d, Constraints& c, const NodeFunction* source,
                                                   const std::optional<NonlinearSpec>& nonlinear,
                                                   const StepperConfig& cfg);

}  // namespace horizon::diffusion
