// The run loop shared by every physics and backend: stepping to output times, probes, checks, signals, checkpoints, summary.
#include "horizon/engine/run_loop.hpp"

#include <fmt/format.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <deque>
#include <filesystem>
#include <limits>

#include "horizon/core/errors.hpp"
#include "horizon/core/signals.hpp"
#include "horizon/core/version.hpp"
#include "horizon/engine/fft.hpp"
#include "horizon/io/csv_stream.hpp"

namespace horizon::engine {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

constexpr double kInf = std::numeric_limits<double>::infinity();

// The first multiple of `interval` after t (tolerance 1e-9 of the interval); infinity without an interval.
double next_multiple(double interval, double t) {
  if (!(interval > 0)) return kInf;
  return (std::floor(t / interval + 1e-9) + 1.0) * interval;
}

// The first of the ascending `times` after t (beyond 1e-12 of it, relative); infinity when none is left.
double next_listed(const std::vector<double>& times, double t) {
  const auto it = std::upper_bound(times.begin(), times.end(), t + 1e-12 * std::max(1.0, std::abs(t)));
  return it == times.end() ? kInf : *it;
}

// Is t one of `times` (within 1e-12 of it, relative)?
bool on_listed(const std::vector<double>& times, double t) {
  const double tol = 1e-12 * std::max(1.0, std::abs(t));
  const auto it = std::lower_bound(times.begin(), times.end(), t - tol);
  return it != times.end() && *it <= t + tol;
}

bool on_multiple(double interval, double t) {
  if (!(interval > 0)) return false;
  const double k = std::round(t / interval);
  return k >= 1 && std::abs(t - k * interval) <= 1e-9 * interval;
}

// FNV-1a 64-bit hash of `s` as 16 hex digits (the checkpoint's deck_hash).
std::string deck_hash(const std::string& s) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return fmt::format("{:016x}", h);
}

// Time steps, accepted, from the loop's point of view.
struct StepLog {
  std::int64_t steps = 0;
  double dt_min = kInf, dt_max = 0, dt_last = 0;
  void accept(double h) {
    ++steps;
    dt_min = std::min(dt_min, h);
    dt_max = std::max(dt_max, h);
    dt_last = h;
  }
};

class Loop {
 public:
  Loop(Model& m, const Schedule& s, const OutputDir& out, const Reduction& red, const RunIdentity& id, bool progress)
      : m_(m), s_(s), out_(out), red_(red), id_(id), progress_(progress && red.root() && isatty(2)) {}

  nlohmann::json run(const std::optional<io::Checkpoint>& restart) {
    const auto wall0 = Clock::now();
    if (restart) {
      n_ = restart->integers.at("step");
      t_ = restart->scalars.at("time");
      // The fixed-step grid t_base + j dt of the run that wrote the checkpoint, so that it continues bit for bit.
      auto tb = restart->scalars.find("grid_t0");
      auto jb = restart->integers.find("grid_step");
      t_base_ = tb != restart->scalars.end() ? tb->second : t_;
      j_ = jb != restart->integers.end() ? jb->second : 0;
      m_.restore(*restart);
    } else {
      m_.start();
    }
    n0_ = n_;
    const std::vector<std::string> cols = m_.probe_columns();
    if (!cols.empty() && red_.root()) {
      std::string header = "step,t";
      for (const auto& c : cols) header += "," + c;
      probes_.emplace(out_.file("probes.csv"), header, restart ? n_ : -1);
    }
    if (!restart) {
      record_probes();
      write_output();
    }
    const auto loop0 = Clock::now();
    last_report_ = loop_start_ = loop0;
    t_first_ = t_;
    // A signal during setup (planning, building the system): stop before the first step.
    int sig = int(red_.max(double(signals::pending())));
    if (!sig && s_.steady) {
      if (!restart) {  // one solve for the data at t_final
        double t = 0, dt = s_.t_final;
        m_.step(t, dt);
        t_ = s_.t_final;
        ++n_;
        log_.accept(s_.t_final);
        failure_ = m_.after_step(n_, t_);
        if (failure_.empty()) record_probes();
      }
      sig = int(red_.max(double(signals::pending())));
    } else if (!sig) {
      while (t_ < s_.t_final && failure_.empty()) {
        step_once();
        if (!failure_.empty()) break;
        if ((sig = int(red_.max(double(signals::pending())))) != 0) break;
      }
    }
    if (progress_) std::fprintf(stderr, "\n");
    const double loop_s = since(loop0);
    if (failure_.empty()) failure_ = m_.check(n_, t_);  // at the end, and never checkpoint a bad state

    nlohmann::json summary = nlohmann::json::object();
    summary["problem"] = id_.problem;
    conclude(summary, sig);
    if (probes_) probes_->flush();

    nlohmann::json physics = m_.summary(t_);
    for (auto it = physics.begin(); it != physics.end(); ++it) summary[it.key()] = it.value();
    const StepperCounts c = m_.counts();
    summary["steps"] = n_;
    summary["steps_total"] = planned_steps();
    summary["steps_this_run"] = n_ - n0_;
    summary["restarted_from_step"] = n0_;
    summary["accepted_steps"] = log_.steps;
    summary["rejected_steps"] = c.rejected;
    summary["operator_applies"] = c.operator_applies;
    summary["dt"] = s_.dt;
    summary["dt_min"] = log_.steps ? log_.dt_min : 0.0;
    summary["dt_max"] = log_.dt_max;
    summary["dt_last"] = log_.dt_last;
    summary["adaptive"] = m_.adaptive();
    summary["t_final"] = s_.t_final;
    summary["t_reached"] = t_;
    nlohmann::json solver = m_.solver_report();
    if (!solver.is_object()) solver = nlohmann::json::object();
    solver["accepted_steps"] = log_.steps;
    solver["rejected_steps"] = c.rejected;
    solver["operator_applies"] = c.operator_applies;
    solver["operator_applies_per_step"] = log_.steps ? double(c.operator_applies) / double(log_.steps) : 0.0;
    solver["dt_min"] = summary["dt_min"];
    solver["dt_max"] = log_.dt_max;
    summary["solver"] = solver;
    if (!checkpoint_file_.empty()) summary["checkpoint"] = checkpoint_file_;
    summary["checkpoints"] = nlohmann::json(std::vector<std::string>(kept_.begin(), kept_.end()));
    summary["outputs"] = outputs_;
    summary["files"] = files();
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    summary["peak_rss_bytes"] = double(ru.ru_maxrss) * 1024.0;  // this process's peak resident set (Linux: KiB)
    summary["wall_seconds"] = since(wall0);
    summary["steps_per_second"] = double(n_ - n0_) / std::max(1e-12, loop_s);
    return summary;
  }

 private:
  // The next time a step must land on: t_final, the next output or checkpoint time, and (adaptive) the next
  // multiple of dt.
  double next_landing() const {
    double t = s_.t_final;
    t = std::min(t, next_multiple(s_.interval, t_));
    t = std::min(t, next_listed(s_.times, t_));
    t = std::min(t, next_multiple(s_.checkpoint_interval, t_));
    if (s_.adaptive) t = std::min(t, next_multiple(s_.dt, t_));
    return t;
  }

  void step_once() {
    const double t_stop = next_landing();
    const double t_before = t_;
    if (!s_.adaptive) {
      // Fixed steps: t = t_base + j dt exactly; a step that would pass t_stop is shortened onto it.
      const double t_reg = t_base_ + double(j_ + 1) * s_.dt;
      double h = s_.dt, t_new = t_reg;
      if (t_reg > t_stop + 1e-9 * s_.dt) {
        h = t_stop - t_;
        t_new = t_stop;
      } else if (std::abs(t_reg - t_stop) <= 1e-9 * s_.dt) {
        t_new = t_stop;  // on the grid within round-off: the landing time itself
      }
      double tt = t_, dd = h;
      m_.step(tt, dd);
      if (t_new == t_reg) {
        ++j_;
      } else {
        t_base_ = t_new;
        j_ = 0;
      }
      t_ = t_new;
    } else {
      double tt = t_, dd = t_stop - t_;
      m_.step(tt, dd);
      t_ = t_stop - tt <= 1e-12 * s_.dt ? t_stop : tt;
    }
    ++n_;
    log_.accept(t_ - t_before);
    failure_ = m_.after_step(n_, t_);
    if (!failure_.empty()) return;
    record_probes();
    const bool at_output = (s_.every > 0 && n_ % s_.every == 0) || on_multiple(s_.interval, t_) ||
                           on_listed(s_.times, t_);
    const bool at_checkpoint = (s_.checkpoint_every > 0 && n_ % s_.checkpoint_every == 0) ||
                               on_multiple(s_.checkpoint_interval, t_);
    if (at_output || at_checkpoint) {
      failure_ = m_.check(n_, t_);
      if (!failure_.empty()) return;
    }
    const bool last = !(t_ < s_.t_final);
    if (at_output && !last) write_output();
    if (at_checkpoint) periodic_checkpoint();
    report();
  }

  // The steps of the whole run: those taken once it completed; for a fixed step an interrupted or failed run adds the
  // steps left on its grid to t_final (output-time landings off the grid add one each); adaptive: those taken.
  std::int64_t planned_steps() const {
    if (s_.adaptive || s_.steady || !(t_ < s_.t_final)) return n_;
    const double left = std::ceil((s_.t_final - t_base_) / s_.dt - 1e-9) - double(j_);
    return n_ + std::int64_t(std::max(0.0, left));
  }

  void report() {
    if (!progress_) return;
    const auto now = Clock::now();
    const bool last = !(t_ < s_.t_final);
    if (std::chrono::duration<double>(now - last_report_).count() <= 0.5 && !last) return;
    last_report_ = now;
    const double el = std::max(1e-9, std::chrono::duration<double>(now - loop_start_).count());
    const double rate = double(n_ - n0_) / el;                // steps per second
    const double sim_rate = (t_ - t_first_) / el;             // simulated time per second
    const double eta = sim_rate > 0 ? (s_.t_final - t_) / sim_rate : 0.0;
    std::fprintf(stderr, "\rhorizon: step %lld  t = %.6g / %.6g  dt = %.3g  %.1f steps/s  ETA %.0f s %s  ",
                 (long long)n_, t_, s_.t_final, log_.dt_last, rate, eta, m_.progress().c_str());
  }

  void record_probes() {
    if (m_.probe_columns().empty()) return;
    std::vector<double> v = m_.probe_values(t_);
    if (probes_) probes_->row(n_, t_, v);
  }

  void write_output() {
    nlohmann::json entries = m_.write_output(out_, n_, t_);
    for (auto& e : entries) outputs_.push_back(e);
    last_output_step_ = n_;
    if (probes_) probes_->flush();
  }

  void write_checkpoint(const std::string& name) {
    io::Checkpoint c = m_.checkpoint(t_);
    c.integers["step"] = n_;
    c.scalars["time"] = t_;
    c.scalars["grid_t0"] = t_base_;
    c.integers["grid_step"] = j_;
    c.strings["problem"] = id_.problem;
    c.strings["deck"] = id_.deck_identity;
    c.strings["deck_resolved"] = id_.deck_resolved;
    c.strings["deck_full"] = id_.deck_full;
    c.strings["deck_hash"] = deck_hash(id_.deck_identity);
    c.strings["overrides"] = nlohmann::json(id_.overrides).dump();
    c.strings["fftw_wisdom"] = export_fft_wisdom();
    c.strings["horizon_version"] = version();
    if (red_.root()) io::write_checkpoint(out_.file(name), c);
    red_.max(0.0);  // the file is complete before any rank goes on
    if (probes_) probes_->flush();
    checkpoint_file_ = name;
    checkpoint_step_ = n_;
  }

  void periodic_checkpoint() {
    const std::string name = fmt::format("checkpoint_{:06d}.h5", n_);
    write_checkpoint(name);
    kept_.push_back(name);
    while (s_.keep_checkpoints > 0 && int(kept_.size()) > s_.keep_checkpoints) {
      if (red_.root()) {
        std::error_code ec;
        std::filesystem::remove(out_.file(kept_.front()), ec);
      }
      kept_.pop_front();
    }
  }

  // failed | interrupted | completed (docs/reliability.md).
  void conclude(nlohmann::json& summary, int sig) {
    if (!failure_.empty()) {
      std::string reason = failure_;
      summary["status"] = "failed";
      summary["exit_code"] = int(kExitRuntime);
      summary["failed_at_step"] = n_;
      if (!checkpoint_file_.empty()) {
        summary["last_good_checkpoint"] = checkpoint_file_;
        summary["last_good_step"] = checkpoint_step_;
        reason += fmt::format("; the last good checkpoint is {} (step {})", checkpoint_file_, checkpoint_step_);
      } else if (s_.checkpoint_every > 0 || s_.checkpoint_interval > 0) {
        reason += "; no checkpoint was written before the failure";
      }
      summary["reason"] = reason;
    } else if (sig) {
      write_checkpoint("checkpoint_interrupted.h5");
      summary["status"] = "interrupted";
      summary["exit_code"] = sig == SIGINT ? int(kExitSigint) : int(kExitSigterm);
      summary["reason"] = fmt::format("interrupted by {} at step {} (t = {:.6g}); continue with --restart {}",
                                      sig == SIGINT ? "SIGINT" : "SIGTERM", n_, t_,
                                      out_.file("checkpoint_interrupted.h5").string());
    } else {
      summary["status"] = "completed";
      if (last_output_step_ != n_) write_output();
      if ((s_.checkpoint_every > 0 || s_.checkpoint_interval > 0) && checkpoint_step_ != n_) periodic_checkpoint();
    }
  }

  std::vector<std::string> files() const {
    std::vector<std::string> f;
    auto add = [&](const std::string& name) {
      if (!name.empty() && std::find(f.begin(), f.end(), name) == f.end()) f.push_back(name);
    };
    for (const auto& e : outputs_)
      if (e.contains("file")) add(e["file"].get<std::string>());
    for (const auto& k : kept_) add(k);
    if (checkpoint_file_ == "checkpoint_interrupted.h5") add(checkpoint_file_);
    if (probes_) add("probes.csv");
    return f;
  }

  Model& m_;
  const Schedule& s_;
  const OutputDir& out_;
  const Reduction& red_;
  const RunIdentity& id_;
  bool progress_;
  std::int64_t n_ = 0, n0_ = 0, j_ = 0, last_output_step_ = -1, checkpoint_step_ = -1;
  double t_ = 0, t_base_ = 0, t_first_ = 0;
  StepLog log_;
  std::string failure_, checkpoint_file_;
  std::deque<std::string> kept_;
  std::optional<io::CsvStream> probes_;
  nlohmann::json outputs_ = nlohmann::json::array();
  Clock::time_point last_report_, loop_start_;
};

}  // namespace

nlohmann::json run(Model& model, const Schedule& s, const OutputDir& out, const Reduction& red, const RunIdentity& id,
                   const std::optional<io::Checkpoint>& restart, bool progress) {
  Loop loop(model, s, out, red, id, progress);
  return loop.run(restart);
}

std::string missing_checkpoint_key(const io::Checkpoint& c) {
  if (!c.integers.count("step")) return "/integers/step";
  if (!c.scalars.count("time")) return "/scalars/time";
  if (!c.strings.count("horizon_version")) return "/strings/horizon_version";
  if (!c.strings.count("deck")) return "/strings/deck";
  return "";
}

}  // namespace horizon::engine
