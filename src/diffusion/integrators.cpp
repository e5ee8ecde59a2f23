// Factory of the RKL2, Crank-Nicolson, backward Euler, BDF2 and steady FCBM-EC solvers (owns the EC system and preconditioner).
#include "horizon/diffusion/integrators.hpp"

#include <algorithm>

#include "horizon/diffusion/bdf2.hpp"
#include "horizon/diffusion/ec_system.hpp"
#include "horizon/diffusion/implicit.hpp"
#include "horizon/diffusion/rkl2.hpp"
#include "horizon/diffusion/steady.hpp"

namespace horizon::diffusion {

const std::vector<std::string>& advanced_integrators() {
  static const std::vector<std::string> names{"rkl2", "cn", "bdf2", "backward_euler"};
  return names;
}

bool is_implicit_integrator(const std::string& name) {
  return name == "cn" || name == "bdf2" || name == "backward_euler" || name == "steady";
}

namespace {

// Owns the system and preconditioner that the inner stepper refers to.
class Owned final : public ReportingStepper {
 public:
  Owned(const Grid& g, Operator& op, const Kernel& k, double nu, const Domain& d, Constraints& c,
        const NodeFunction* src, const AdvancedConfig& cfg)
      : sys_(g, op, d, c, src, cfg.threads) {
    if (is_implicit_integrator(cfg.integrator)) pc_ = std::make_unique<PeriodicPreconditioner>(g, k, nu, d, cfg.threads, cfg.planner);
    if (cfg.integrator == "rkl2") inner_ = make_rkl2_stepper(sys_, cfg);
    else if (cfg.integrator == "cn") inner_ = make_theta_stepper(sys_, *pc_, 0.5, cfg);
    else if (cfg.integrator == "backward_euler") inner_ = make_theta_stepper(sys_, *pc_, 1.0, cfg);
    else if (cfg.integrator == "bdf2") inner_ = make_bdf2_stepper(sys_, *pc_, cfg);
    else inner_ = make_steady_stepper(sys_, *pc_, cfg);
  }
  void initialize(double* u, double t0) override { inner_->initialize(u, t0); }
  void step(double* u, std::int64_t n) override { inner_->step(u, n); }
  void resume(double* u) override { inner_->resume(u); }
  nlohmann::json report() const override { return inner_->report(); }

 private:
  EcSystem sys_;
  std::unique_ptr<PeriodicPreconditioner> pc_;
  std::unique_ptr<ReportingStepper> inner_;
};

}  // namespace

std::unique_ptr<ReportingStepper> make_advanced_stepper(const Grid& g, Operator& op, const Kernel& k, double nu,
                                                        const Domain& d, Constraints& c, const NodeFunction* source,
                                                        const AdvancedConfig& cfg) {
  return std::make_unique<Owned>(g, op, k, nu, d, c, source, cfg);
}

}  // namespace horizon::diffusion
