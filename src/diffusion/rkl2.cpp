// RKL2 super-time-stepping (Meyer, Balsara & Aslam, J. Comput. Phys. 257 (2014)) with constraints at every stage.
#include "horizon/diffusion/rkl2.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace horizon::diffusion {

int rkl2_stages(double rate, double dt, double safety) {
  const double X = rate * dt / safety;
  int s = int(std::ceil((-1.0 + std::sqrt(9.0 + 8.0 * X)) / 2.0 - 1e-12));
  return std::max(s, 2);
}

namespace {

class Rkl2Stepper final : public ReportingStepper {
 public:
  Rkl2Stepper(EcSystem& sys, const AdvancedConfig& cfg) : sys_(sys), cfg_(cfg) {
    s_ = std::max(rkl2_stages(cfg.rate, cfg.dt, cfg.safety), cfg.stages);
    const std::size_t n = sys.size();
    y0_.resize(n);
    f0_.resize(n);
    a_.resize(n);
    b_.resize(n);
    c_.resize(n);
    f_.resize(n);
    coefficients();
  }

  void initialize(double* u, double t0) override {
    sys_.gather(u, y0_.data());
    sys_.expand(y0_.data(), t0, u);
  }
  void resume(double*) override {}

  void step(double* u, std::int64_t n) override {
    const double dt = cfg_.dt, t = double(n) * dt;
    const std::size_t N = sys_.size();
    const int th = sys_.threads();
    sys_.gather(u, y0_.data());
    sys_.rhs(y0_.data(), t, f0_.data());
    // Y1 = Y0 + mu~_1 dt F(Y0); a = Y_{j-2}, b = Y_{j-1}, c = Y_j.
    double *ym2 = a_.data(), *ym1 = b_.data(), *yj = c_.data();
    const double* y0 = y0_.data();
    const double* f0 = f0_.data();
    double* f = f_.data();
    {
      const double m1 = mt_[1] * dt;
#pragma omp parallel for num_threads(th) schedule(static)
      for (std::int64_t i = 0; i < std::int64_t(N); ++i) {
        ym2[i] = y0[i];
        ym1[i] = y0[i] + m1 * f0[i];
      }
    }
    for (int j = 2; j <= s_; ++j) {
      sys_.rhs(ym1, t + ct_[std::size_t(j - 1)] * dt, f);  // constraints on Y_{j-1} at its stage time
      const double mu = mu_[std::size_t(j)], nv = nu_[std::size_t(j)], r = 1.0 - mu - nv;
      const double mtd = mt_[std::size_t(j)] * dt, gtd = gt_[std::size_t(j)] * dt;
#pragma omp parallel for num_threads(th) schedule(static)
      for (std::int64_t i = 0; i < std::int64_t(N); ++i)
        yj[i] = mu * ym1[i] + nv * ym2[i] + r * y0[i] + mtd * f[i] + gtd * f0[i];
      double* tmp = ym2;
      ym2 = ym1;
      ym1 = yj;
      yj = tmp;
    }
    sys_.expand(ym1, t + dt, u);  // c_s = 1
    steps_ += 1;
  }

  nlohmann::json report() const override {
    return {{"rkl2_stages", s_}, {"operator_applies", sys_.applies()},
            {"operator_applies_per_step", steps_ > 0 ? double(sys_.applies()) / double(steps_) : 0.0}};
  }

 private:
  void coefficients() {
    const int s = s_;
    std::vector<double> b(std::size_t(s + 1));
    for (int j = 0; j <= s; ++j) b[std::size_t(j)] = j <= 2 ? 1.0 / 3.0 : (double(j) * j + j - 2.0) / (2.0 * j * (j + 1.0));
    const double w1 = 4.0 / (double(s) * s + s - 2.0);
    mu_.assign(std::size_t(s + 1), 0.0);
    nu_ = mu_;
    mt_ = mu_;
    gt_ = mu_;
    ct_ = mu_;
    mt_[1] = b[1] * w1;
    ct_[0] = 0.0;
    ct_[1] = mt_[1];
    for (int j = 2; j <= s; ++j) {
      const std::size_t J = std::size_t(j);
      mu_[J] = (2.0 * j - 1.0) / j * b[J] / b[J - 1];
      nu_[J] = -(j - 1.0) / j * b[J] / b[J - 2];
      mt_[J] = mu_[J] * w1;
      gt_[J] = -(1.0 - b[J - 1]) * mt_[J];
      // Stage times from the same recurrence applied to u' = 1 (exact for the time variable).
      ct_[J] = mu_[J] * ct_[J - 1] + nu_[J] * ct_[J - 2] + mt_[J] + gt_[J];
    }
  }

  EcSystem& sys_;
  AdvancedConfig cfg_;
  int s_ = 2;
  std::vector<double> mu_, nu_, mt_, gt_, ct_;
  std::vector<double> y0_, f0_, a_, b_, c_, f_;
  std::int64_t steps_ = 0;
};

}  // namespace

std::unique_ptr<ReportingStepper> make_rkl2_stepper(EcSystem& sys, const AdvancedConfig& cfg) {
  return std::make_unique<Rkl2Stepper>(sys, cfg);
}

}  // namespace horizon::diffusion
