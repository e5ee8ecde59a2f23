// Direct steady-state solve of the constrained PD diffusion equation (time.mode: steady).
#include "horizon/diffusion/steady.hpp"

#include <cmath>
#include <vector>

namespace horizon::diffusion {
namespace {

class SteadyStepper final : public ReportingStepper {
 public:
  SteadyStepper(EcSystem& sys, PeriodicPreconditioner& pc, const AdvancedConfig& cfg)
      : sys_(sys), solver_(sys, pc, cfg.krylov), cfg_(cfg) {}

  void initialize(double* u, double t0) override {
    std::vector<double> x(sys_.size());
    sys_.gather(u, x.data());
    sys_.expand(x.data(), t0, u);
  }
  void resume(double*) override {}

  void step(double* u, std::int64_t n) override {
    const double t = double(n + 1) * cfg_.dt;
    const std::size_t N = sys_.size();
    std::vector<double> x(N), b(N), f(N);
    sys_.gather(u, x.data());
    sys_.forcing(t, b.data());
    solver_.solve(0.0, 1.0, b.data(), x.data());  // (-J) x = F(0, t)  <=>  J x + F(0, t) = F(x, t) = 0
    sys_.rhs(x.data(), t, f.data());
    double rf = 0, rb = 0;
    for (std::size_t i = 0; i < N; ++i) {
      rf += f[i] * f[i];
      rb += b[i] * b[i];
    }
    residual_ = rb > 0 ? std::sqrt(rf / rb) : std::sqrt(rf);
    sys_.expand(x.data(), t, u);
  }

  nlohmann::json report() const override {
    nlohmann::json j = solver_.report();
    j["steady_relative_residual"] = residual_;
    return j;
  }

 private:
  EcSystem& sys_;
  ShiftedSolver solver_;
  AdvancedConfig cfg_;
  double residual_ = 0;
};

}  // namespace

std::unique_ptr<ReportingStepper> make_steady_stepper(EcSystem& sys, PeriodicPreconditioner& pc, const AdvancedConfig& cfg) {
  return std::make_unique<SteadyStepper>(sys, pc, cfg);
}

}  // namespace horizon::diffusion
