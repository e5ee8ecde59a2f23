// The mechanics run as the engine's run loop sees it (system, stepper, state), and `problem: mechanics`.
#pragma once
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "horizon/core/deck.hpp"
#include "horizon/core/problem.hpp"
#include "horizon/engine/run_loop.hpp"
#include "horizon/io/field_series.hpp"
#include "horizon/mechanics/spec.hpp"
#include "horizon/mechanics/system.hpp"

namespace horizon::mechanics {

/// System + stepper + state of one mechanics run; outputs fields (u, v, W, damage, lambda), energy_history.csv and the
/// summary (energy, max_damage, crack_length, errors against `exact`).
class Model final : public engine::Model {
 public:
  /// `out`: the run's output directory, where energy_history.csv is also written at checkpoints and the summary
  /// (null in tests that drive the model without a run).
  Model(const MechanicsSpec& spec, int threads, const OutputDir* out = nullptr);
  ~Model() override;
  void start() override;
  void restore(const io::Checkpoint& c) override;
  void step(double& t, double& dt) override;
  bool adaptive() const override { return false; }
  engine::StepperCounts counts() const override { return stepper_->counts(); }
  nlohmann::json solver_report() const override { return stepper_->report(); }
  std::string after_step(std::int64_t step, double t) override;
  std::string check(std::int64_t step, double t) override;
  std::vector<std::string> probe_columns() const override { return {}; }
  std::vector<double> probe_values(double) override { return {}; }
  nlohmann::json write_output(const OutputDir& out, std::int64_t step, double t) override;
  io::Checkpoint checkpoint(double t) override;
  nlohmann::json summary(double t) override;
  std::string progress() const override;

  System& system() { return *sys_; }
  State& state() { return st_; }
  /// Damage phi = 1 - (bonds to lambda = 1 nodes) / (bonds at t = 0) on Omega nodes (1 where lambda = 0), into out.
  void damage(double* out);
  /// max |u - exact| / max |exact| over the free Omega nodes at time t (needs `exact`), and the max-norm of exact.
  std::array<double, 2> error(double t);

 private:
  void energy_row(std::int64_t step, double t);
  double crack_tip();
  nlohmann::json crack_measures();
  std::string not_finite_hint() const;
  void write_history(const OutputDir& out);

  const MechanicsSpec& spec_;
  int threads_;
  const OutputDir* out_ = nullptr;  // the run's output directory (null: tests); outlives the model
  std::unique_ptr<System> sys_;
  std::unique_ptr<Stepper> stepper_;
  State st_;
  std::unique_ptr<io::FieldSeriesWriter> series_;
  std::string energy_csv_;
  bool restarted_ = false, history_continued_ = false;
  std::int64_t restart_step_ = 0;
  double restart_t_ = 0, tip0_ = 0, energy0_ = 0, last_tip_ = 0;
  std::int64_t last_tip_broken_ = -1;
  std::vector<std::array<double, 2>> tip_history_;  // (t, tip) while the crack grows
};

/// `problem: mechanics` (registry entry).
std::unique_ptr<Problem> make_mechanics_problem(const DeckNode& root);

}  // namespace horizon::mechanics
