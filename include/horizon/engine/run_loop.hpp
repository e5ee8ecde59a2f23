// The one run loop: output schedule, probes, solution checks, signals, checkpoints, conclusion and summary, for every physics.
#pragma once
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "horizon/core/output.hpp"
#include "horizon/engine/reduction.hpp"
#include "horizon/engine/stepper.hpp"
#include "horizon/io/checkpoint.hpp"

namespace horizon::engine {

/// When the loop steps, writes and checkpoints (validated values, time units).
struct Schedule {
  double t_final = 0;                 ///< the asked end time; the last step is shortened to land on it
  double dt = 0;                      ///< fixed step; adaptive: the largest step (steps land on its multiples)
  bool adaptive = false;
  bool steady = false;                ///< one step from 0 to t_final (a steady solve)
  std::int64_t every = 0;             ///< outputs every N accepted steps (0: none between the first and the last)
  double interval = 0;                ///< outputs every `interval` of simulated time (0: none); steps land on them
  std::vector<double> times;          ///< outputs at these times too (ascending); steps land on them
  std::int64_t checkpoint_every = 0;  ///< checkpoints every N accepted steps
  double checkpoint_interval = 0;     ///< checkpoints every interval of simulated time
  int keep_checkpoints = 2;           ///< periodic checkpoints kept (0: all)
};

/// Copies a spec's output section (every, interval, times, checkpoint_every, checkpoint_interval, keep_checkpoints: the
/// same fields in every physics' spec) into the schedule.
template <class Output>
void set_output_times(Schedule& s, const Output& o) {
  s.every = o.every;
  s.interval = o.interval;
  s.times = o.times;
  s.checkpoint_every = o.checkpoint_every;
  s.checkpoint_interval = o.checkpoint_interval;
  s.keep_checkpoints = o.keep_checkpoints;
}

/// One physics' system, stepper and state as the loop drives it. New physics implement a Model, never a loop.
/// Every method may be collective (MPI): all ranks call them in the same order.
class Model {
 public:
  virtual ~Model() = default;
  /// A fresh start at t = 0.
  virtual void start() = 0;
  /// Continues from a checkpoint this model wrote (its arrays and scalars).
  virtual void restore(const io::Checkpoint& c) = 0;
  /// One stepper step (BasicStepper::step: t and dt in and out).
  virtual void step(double& t, double& dt) = 0;
  virtual bool adaptive() const = 0;
  virtual StepperCounts counts() const = 0;
  /// Method-specific figures for summary.json `solver`.
  virtual nlohmann::json solver_report() const = 0;
  /// After every accepted step: per-step work (the error against an exact solution); "" or the failure reason.
  virtual std::string after_step(std::int64_t step, double t) = 0;
  /// "" when the state is finite and within its blow-up bound, else the failure reason (naming step and t).
  virtual std::string check(std::int64_t step, double t) = 0;
  /// Probe columns ("u0", ...) and their values at the loop's time t (on every rank).
  virtual std::vector<std::string> probe_columns() const = 0;
  virtual std::vector<double> probe_values(double t) = 0;
  /// Writes the outputs of time t (fields, CSV, slices) into `out`; returns summary.json `outputs` entries
  /// ({step, t, file, ...}). `first_of_run` is true for the first write of this process (series files start or, on a
  /// restart, append).
  virtual nlohmann::json write_output(const OutputDir& out, std::int64_t step, double t) = 0;
  /// The state as checkpoint arrays/scalars (gathered on rank 0; the loop adds step, time and the deck identity).
  virtual io::Checkpoint checkpoint(double t) = 0;
  /// The physics' summary.json keys at the end (t: the time reached).
  virtual nlohmann::json summary(double t) = 0;
  /// Text for the progress line after "t = ..." (e.g. "max|u| 0.93"); empty by default.
  virtual std::string progress() const { return {}; }
};

/// What checkpoints must carry so that a restart can refuse another deck (docs/reliability.md).
struct RunIdentity {
  std::string problem;
  std::string deck_identity;  ///< resolved deck without output/reference/backend/t_final
  std::string deck_resolved;  ///< the same with t_final (the key-by-key comparison)
  std::string deck_full;      ///< the whole resolved deck (the default deck of `--restart` without a deck file)
  std::vector<std::string> overrides;  ///< the command line's key=value overrides (re-applied on a restart)
};

/// Runs `model` to s.t_final (or from `restart`) and returns the summary (status completed | interrupted | failed,
/// exit_code, steps, rejected_steps, dt_min/dt_max/dt_last, operator_applies, t_final (asked), t_reached, outputs,
/// checkpoints, probes, wall_seconds, the model's keys). Fixed steps keep t_n = t_base + n dt exactly (t_base: 0, or
/// the last landing on an output time that was not on the grid); the last step is shortened to land on t_final and
/// every output time. Signals are answered within one step (a checkpoint_interrupted.h5, status interrupted). A solution
/// check runs at every output, checkpoint and at the end; a failed one ends the run (status failed, the last good
/// checkpoint named; a bad state is never checkpointed). probes.csv is streamed and flushed at every output and
/// checkpoint. `progress`: a progress line on stderr.
nlohmann::json run(Model& model, const Schedule& s, const OutputDir& out, const Reduction& red, const RunIdentity& id,
                   const std::optional<io::Checkpoint>& restart, bool progress);

/// The common checkpoint keys a restart checks (step, time, horizon_version, deck strings); "" when `c` has them.
std::string missing_checkpoint_key(const io::Checkpoint& c);

}  // namespace horizon::engine
